"""The Lynxmotion SSC-32 servo backend: driver, protocol, transports, calibration, real-time loop."""
