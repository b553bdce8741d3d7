//! Drawing helpers: positions the app's rendering needs that the planner does not (the cylinders'
//! pins, the joints of a ghost arm), computed from the machine as the core loads it.

use hydroplan_core::{Joints, Machine};
use nalgebra::{Point3, Vector3};

/// World-frame pin positions of the boom and stick cylinders at joint angles q, for drawing:
/// [(boom base pin, boom rod pin), (stick base pin, stick rod pin)], each pair the pin-to-pin
/// length l(θ) of eq. (2.5) apart.
pub fn cylinder_pins(machine: &Machine, q: &Joints) -> [([f64; 3], [f64; 3]); 2] {
    let poses = machine.chain.world_from_moving(q);
    let cyl = [&machine.hydraulics.boom, &machine.hydraulics.stick];
    std::array::from_fn(|c| {
        let joint = c + 1; // boom = chain joint 1, stick = 2
        let (pp, pr) = cyl[c].pins();
        // In-plane coordinates (along x, along the joint's positive rotation from x) → link frame.
        let plane = |p: [f64; 2], axis: Vector3<f64>| {
            let up = axis.cross(&Vector3::x()); // x rotated +90° about the axis
            Vector3::x() * p[0] + up * p[1]
        };
        let j = &machine.chain.joints[joint];
        let parent_pose = poses[joint - 1] * j.parent_from_joint;
        let base = parent_pose * Point3::from(plane(pp, j.axis));
        let rod = poses[joint] * Point3::from(plane(pr, j.axis));
        ([base.x, base.y, base.z], [rod.x, rod.y, rod.z])
    })
}

/// The joints' origins from the swing to the stick, then the grapple (m, base frame).
pub fn arm_points(machine: &Machine, q: &Joints) -> Vec<[f64; 3]> {
    let mut out: Vec<[f64; 3]> = machine
        .chain
        .world_from_moving(q)
        .iter()
        .map(|pose| {
            let t = pose.translation.vector;
            [t.x, t.y, t.z]
        })
        .collect();
    out.push(machine.forward(q));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn drawn_cylinder_pins_are_l_of_theta_apart() {
        let m = Machine::bundled().unwrap();
        let q = [0.4, 0.2, -1.7];
        let pins = cylinder_pins(&m, &q);
        let d =
            |a: [f64; 3], b: [f64; 3]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        assert_relative_eq!(d(pins[0].0, pins[0].1), m.hydraulics.boom.length(q[1]), epsilon = 1e-9);
        assert_relative_eq!(d(pins[1].0, pins[1].1), m.hydraulics.stick.length(q[2]), epsilon = 1e-9);
    }
}
