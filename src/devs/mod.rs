//! A generic DEVS kernel (eq. 6-14): atomic and coupled models and an abstract simulator. Knows nothing of robots.
