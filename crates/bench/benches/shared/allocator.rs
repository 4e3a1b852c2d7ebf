//! The allocator the `swarmlabel` program runs with (see its `main.rs`), so that the benches time what users
//! run. Included by `#[path]` into each bench and example.

#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;
