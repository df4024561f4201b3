//! FK and Jacobian do not touch the heap.
use ivf_kinematics::{kuka_lbr_med7_r800, KinematicsData, Q7};
use ivf_testkit::alloc::{count_allocations, CountingAllocator};

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

#[test]
fn fk_and_jacobian_do_not_allocate() {
    let kuka = kuka_lbr_med7_r800();
    let mut data = KinematicsData::new(&kuka);
    let ((), n) = count_allocations(|| {
        for k in 0..1000 {
            let q = Q7::from_element(k as f64 * 1e-3);
            kuka.fk_jacobian(&q, &mut data);
        }
    });
    assert_eq!(n, 0);
    // The counter does count: a Vec allocates.
    let (v, n) = count_allocations(|| vec![1u8; 16]);
    assert_eq!((v.len(), n), (16, 1));
}
