//! drklc
