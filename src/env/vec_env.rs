//! The vector environment (K SUMO instances).
