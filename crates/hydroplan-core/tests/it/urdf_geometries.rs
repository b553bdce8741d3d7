//! The bundled machine file uses only the geometries of the URDF specification (box, cylinder,
//! sphere, mesh), so every URDF reader opens it: urdfdom before 5.1 (the ROS distributions,
//! Pinocchio's packages) rejects a `<capsule>` with "Could not parse collision element".

use std::path::Path;

use hydroplan_core::Machine;
use urdf_rs::Geometry;

/// The geometry's element name, or `None` for one the URDF specification lacks.
fn urdf_1_0_name(g: &Geometry) -> Option<&'static str> {
    match g {
        Geometry::Box { .. } => Some("box"),
        Geometry::Cylinder { .. } => Some("cylinder"),
        Geometry::Sphere { .. } => Some("sphere"),
        Geometry::Mesh { .. } => Some("mesh"),
        Geometry::Capsule { .. } => None,
    }
}

fn assert_specification_geometries(robot: &urdf_rs::Robot, source: &str) {
    for link in &robot.links {
        let visuals = link.visual.iter().map(|v| &v.geometry);
        let collisions = link.collision.iter().map(|c| &c.geometry);
        for g in visuals.chain(collisions) {
            assert!(
                urdf_1_0_name(g).is_some(),
                "{source}: link '{}' has {g:?}, not a URDF geometry (box, cylinder, sphere, mesh)",
                link.name
            );
        }
    }
}

#[test]
fn the_bundled_urdf_uses_only_specification_geometries() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/cat215b/cat215b.urdf");
    let robot = urdf_rs::read_file(&file).expect("the bundled URDF parses");
    assert_specification_geometries(&robot, "assets/cat215b/cat215b.urdf");
    // The copy built into the program is the same file.
    let machine = Machine::bundled().expect("the bundled machine loads");
    assert_specification_geometries(&machine.urdf, "the built-in machine");
    // A reader that skips unknown tags would not notice one: none is in the text either.
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(!text.contains("<capsule"), "the URDF text holds a <capsule> element");
}

#[test]
fn the_grapple_is_a_cylinder_capped_by_spheres_of_its_radius() {
    let machine = Machine::bundled().unwrap();
    let link = machine
        .urdf
        .links
        .iter()
        .find(|l| l.name == "end_effector")
        .expect("an end_effector link");
    let cylinders: Vec<_> = link
        .collision
        .iter()
        .filter_map(|c| match c.geometry {
            Geometry::Cylinder { radius, length } => Some((c.origin.xyz.0, radius, length)),
            _ => None,
        })
        .collect();
    let [(centre, radius, length)] = cylinders[..] else {
        panic!("the grapple has one collision cylinder, found {}", cylinders.len())
    };
    let mut ends: Vec<f64> = link
        .collision
        .iter()
        .filter_map(|c| match c.geometry {
            Geometry::Sphere { radius: r } => {
                assert_eq!(r, radius, "a cap's radius is the cylinder's");
                let p = c.origin.xyz.0;
                assert_eq!(
                    (p[0], p[1]),
                    (centre[0], centre[1]),
                    "a cap lies on the cylinder's axis"
                );
                Some(p[2] - centre[2])
            }
            _ => None,
        })
        .collect();
    ends.sort_by(f64::total_cmp);
    assert_eq!(
        ends,
        [-0.5 * length, 0.5 * length],
        "one cap at each end of the cylinder"
    );
}
