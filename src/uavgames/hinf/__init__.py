"""H-infinity static output-feedback design (seed chapter 4)."""
