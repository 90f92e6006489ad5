//! The counting global allocator of the tests and benchmarks (see
//! [`rts_plugin_api::alloc_count`], where it lives so that plugin libraries can count too).

pub use rts_plugin_api::alloc_count::{allocations, CountingAllocator};
