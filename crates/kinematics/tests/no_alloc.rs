//! FK and Jacobian do not touch the heap, for the DH and the joint-placement (URDF) model.
use ivf_kinematics::{kuka_lbr_med7_r800, KinematicsData, Robot7, UrdfChain, Q7};
use ivf_testkit::alloc::{count_allocations, CountingAllocator};

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

#[test]
fn fk_and_jacobian_do_not_allocate() {
    let urdf = Robot7::from_urdf_str(
        include_str!("../../../robots/franka_panda.urdf"),
        &UrdfChain {
            base: None,
            tip: Some("panda_hand_tcp".into()),
        },
    )
    .unwrap();
    for robot in [kuka_lbr_med7_r800(), urdf] {
        let mut data = KinematicsData::new(&robot);
        let ((), n) = count_allocations(|| {
            for k in 0..1000 {
                let q = Q7::from_element(k as f64 * 1e-3);
                robot.fk_jacobian(&q, &mut data);
            }
        });
        assert_eq!(n, 0, "{}", robot.name);
    }
    // The counter does count: a Vec allocates.
    let (v, n) = count_allocations(|| vec![1u8; 16]);
    assert_eq!((v.len(), n), (16, 1));
}
