//! Fixtures shared by pumaga's integration tests.
