"""Co-simulation of the semi-mobile haptic interface: SSP I/O, masters, metrics, plots, CLI."""
