//! Simulation and control.
