//! Benchmarks of the gross-motion planner (placeholder until integration: one plan around a wall).

fn main() {
    divan::main();
}
