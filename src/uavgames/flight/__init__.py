"""Software-in-the-loop flight stack (seed sections 2.4.1-2.4.2, 2.5): MAVLink 2 over UDP between a
master (flight state machine + formation controller) and virtual vehicles (the chapter-2 model and
inner loop in real time), a motion-capture stream, lossy links for testing, crash-safe logs.

Modules: :mod:`.frames` (NED <-> the package's z-up frame, once, at the boundary), :mod:`.link`
(pymavlink codec on a UDP socket, with counters), :mod:`.relay` (lossy loopback relay),
:mod:`.vehicle` (virtual vehicle process), :mod:`.fsm` (flight state machine), :mod:`.master`.
"""
