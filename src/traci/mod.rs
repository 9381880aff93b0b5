//! The in-house TraCI client.
