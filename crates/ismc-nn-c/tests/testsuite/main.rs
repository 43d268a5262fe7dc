//! The integration tests of `ismc-nn-c`, one test binary with a module per topic.

mod abi;
mod header;
