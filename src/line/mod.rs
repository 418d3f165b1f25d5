//! The line model of the paper (eq. 15-33): devices, acceptor, robot generator and the experimental frame.
