//! A dense solve makes no heap allocation.

use ivf_qp::{GoldfarbIdnani, QpSolver, QpStatus};
use ivf_testkit::alloc::{count_allocations, CountingAllocator};
use ivf_testkit::qp::{random_problem, Rng};

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

#[test]
fn dense_solve_does_not_allocate() {
    let mut rng = Rng(5);
    let problems: Vec<_> = (0..200)
        .map(|k| random_problem(&mut rng, k % 2 == 0))
        .collect();
    let mut solver = GoldfarbIdnani::<7, 6>::default();
    let (solved, n) = count_allocations(|| {
        problems
            .iter()
            .filter(|p| solver.solve(p).status == QpStatus::Solved)
            .count()
    });
    assert_eq!(solved, 200);
    assert_eq!(n, 0, "{n} allocations in 200 solves");
}
