//! URDF loading (urdf-rs) into a [`RobotModel`].
//!
//! Supported: `revolute`, `prismatic` and `fixed` joints (revolute and
//! prismatic need `<limit lower=".." upper="..">`), and collision geometry
//! `<box>`, `<cylinder>`, `<capsule>`, `<sphere>`. Everything else (meshes,
//! `continuous`/`floating`/`planar` joints) is an error naming the element.
//!
//! **Capsules.** Standard URDF has no capsule, so link capsules are written
//! as `<cylinder length="L" radius="r">` and read as the capsule whose core
//! segment is the cylinder's axis (length `L`) swept by a ball of radius `r`:
//! it contains the cylinder and adds a half-ball of radius `r` past each flat
//! end, which is exactly the link shape of MuJoCo's `fromto` capsules and of
//! the bench scene format (the segment from joint to joint, radius `r`). The
//! `<capsule length="L" radius="r">` extension maps to the same shape.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use waymaker::{Error, Result};

use crate::model::{Collision, Joint, JointKind, Link, RobotModel, Shape};

impl RobotModel {
    /// Loads a URDF file; errors name the file and the element.
    pub fn from_urdf_file(path: &Path) -> Result<RobotModel> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        load_urdf_str(&text, &path.display().to_string())
    }

    /// Loads URDF text; `origin` names the source in errors.
    pub fn from_urdf_str(text: &str, origin: &str) -> Result<RobotModel> {
        load_urdf_str(text, origin)
    }
}

fn load_urdf_str(text: &str, file: &str) -> Result<RobotModel> {
    prevalidate(text, file)?;
    let robot = urdf_rs::read_from_string(text)
        .map_err(|e| Error::model(file, "<robot>", e.to_string()))?;
    build_model(&robot, file)
}

fn line_of(doc: &roxmltree::Document, node: roxmltree::Node) -> u32 {
    doc.text_pos_at(node.range().start).row
}

/// Checks the elements urdf-rs would accept silently or report without
/// naming them: joint types, limits, geometry kinds.
fn prevalidate(text: &str, file: &str) -> Result<()> {
    let doc = roxmltree::Document::parse(text)
        .map_err(|e| Error::model(file, "<xml>", format!("not well-formed XML: {e}")))?;
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(Error::model(
            file,
            format!("<{}>", root.tag_name().name()),
            "expected the root element <robot>",
        ));
    }
    for node in root.children().filter(|n| n.is_element()) {
        let line = line_of(&doc, node);
        match node.tag_name().name() {
            "joint" => {
                let name = node.attribute("name").unwrap_or("");
                let element = format!("joint \"{name}\" (line {line})");
                if name.is_empty() {
                    return Err(Error::model(file, element, "missing attribute name"));
                }
                let kind = node.attribute("type").unwrap_or("");
                match kind {
                    "revolute" | "prismatic" => {
                        let limit = node
                            .children()
                            .find(|c| c.has_tag_name("limit"))
                            .ok_or_else(|| {
                                Error::model(
                                    file,
                                    element.clone(),
                                    format!(
                                        "a {kind} joint needs <limit lower=\"..\" upper=\"..\" velocity=\"..\"/>"
                                    ),
                                )
                            })?;
                        for attr in ["lower", "upper"] {
                            let value = limit.attribute(attr).ok_or_else(|| {
                                Error::model(
                                    file,
                                    format!("{element} <limit>"),
                                    format!("missing attribute {attr} (a finite number)"),
                                )
                            })?;
                            if !value.trim().parse::<f64>().is_ok_and(f64::is_finite) {
                                return Err(Error::model(
                                    file,
                                    format!("{element} <limit {attr}>"),
                                    format!("expected a finite number, got \"{value}\""),
                                ));
                            }
                        }
                    }
                    "fixed" => {}
                    "" => {
                        return Err(Error::model(
                            file,
                            element,
                            "missing attribute type (revolute, prismatic or fixed)",
                        ))
                    }
                    other => {
                        return Err(Error::model(
                            file,
                            element,
                            format!(
                                "unsupported joint type \"{other}\": expected revolute, prismatic or fixed"
                            ),
                        ))
                    }
                }
            }
            "link" => {
                let name = node.attribute("name").unwrap_or("");
                let element = format!("link \"{name}\" (line {line})");
                if name.is_empty() {
                    return Err(Error::model(file, element, "missing attribute name"));
                }
                for collision in node.children().filter(|c| c.has_tag_name("collision")) {
                    let cline = line_of(&doc, collision);
                    let geometry = collision
                        .children()
                        .find(|c| c.has_tag_name("geometry"))
                        .ok_or_else(|| {
                            Error::model(
                                file,
                                format!("{element} <collision> (line {cline})"),
                                "missing <geometry>",
                            )
                        })?;
                    let shapes: Vec<_> = geometry.children().filter(|c| c.is_element()).collect();
                    if shapes.len() != 1 {
                        return Err(Error::model(
                            file,
                            format!("{element} <collision> (line {cline}) <geometry>"),
                            format!("expected exactly one shape, got {}", shapes.len()),
                        ));
                    }
                    let shape = shapes[0];
                    let tag = shape.tag_name().name();
                    if !matches!(tag, "box" | "cylinder" | "capsule" | "sphere") {
                        return Err(Error::model(
                            file,
                            format!("{element} <collision> <{tag}> (line {})", line_of(&doc, shape)),
                            format!(
                                "unsupported collision geometry \"{tag}\": expected box, cylinder, capsule or sphere"
                            ),
                        ));
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
        UnitQuaternion::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]),
    )
}

fn shape(geometry: &urdf_rs::Geometry, file: &str, element: &str) -> Result<Shape> {
    let positive = |what: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(Error::model(
                file,
                element,
                format!("{what} must be a finite number > 0, got {v}"),
            ))
        }
    };
    Ok(match geometry {
        urdf_rs::Geometry::Box { size } => Shape::Box {
            half_extents: Vector3::new(
                positive("box size x", size[0])? * 0.5,
                positive("box size y", size[1])? * 0.5,
                positive("box size z", size[2])? * 0.5,
            ),
        },
        urdf_rs::Geometry::Cylinder { radius, length }
        | urdf_rs::Geometry::Capsule { radius, length } => Shape::Capsule {
            length: positive("length", *length)?,
            radius: positive("radius", *radius)?,
        },
        urdf_rs::Geometry::Sphere { radius } => Shape::Sphere {
            radius: positive("radius", *radius)?,
        },
        urdf_rs::Geometry::Mesh { .. } => {
            return Err(Error::model(
                file,
                element,
                "unsupported collision geometry mesh: expected box, cylinder, capsule or sphere",
            ))
        }
    })
}

fn build_model(robot: &urdf_rs::Robot, file: &str) -> Result<RobotModel> {
    let mut index: HashMap<&str, usize> = HashMap::new();
    for (k, link) in robot.links.iter().enumerate() {
        if index.insert(link.name.as_str(), k).is_some() {
            return Err(Error::model(
                file,
                format!("link \"{}\"", link.name),
                "duplicate link name",
            ));
        }
    }
    let mut parent_of: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    for (k, joint) in robot.joints.iter().enumerate() {
        let element = format!("joint \"{}\"", joint.name);
        let find = |which: &str, name: &str| {
            index.get(name).copied().ok_or_else(|| {
                Error::model(
                    file,
                    format!("{element} <{which}>"),
                    format!("no link named \"{name}\""),
                )
            })
        };
        let parent = find("parent", &joint.parent.link)?;
        let child = find("child", &joint.child.link)?;
        if parent_of[child].is_some() {
            return Err(Error::model(
                file,
                format!("{element} <child>"),
                format!("link \"{}\" already has a parent joint", joint.child.link),
            ));
        }
        parent_of[child] = Some(k);
        children[parent].push(k);
    }
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&k| parent_of[k].is_none())
        .collect();
    if roots.len() != 1 {
        let names: Vec<&str> = roots
            .iter()
            .map(|&k| robot.links[k].name.as_str())
            .collect();
        return Err(Error::model(
            file,
            "<robot>",
            format!("expected one root link (a tree), found {names:?}"),
        ));
    }
    // Depth-first from the root, joints in file order: parents before children.
    let mut order = Vec::new(); // urdf link indices in model order
    let mut joint_order = Vec::new(); // urdf joint indices in model order
    let mut depth = vec![0usize; robot.links.len()];
    let mut stack = vec![roots[0]];
    while let Some(l) = stack.pop() {
        order.push(l);
        for &k in children[l].iter().rev() {
            let c = index[robot.joints[k].child.link.as_str()];
            depth[c] = depth[l] + 1;
            stack.push(c);
        }
        if let Some(k) = parent_of[l] {
            joint_order.push(k);
        }
    }
    if order.len() != robot.links.len() {
        return Err(Error::model(file, "<robot>", "the joints form a cycle"));
    }
    let mut new_index = vec![0; robot.links.len()];
    for (m, &l) in order.iter().enumerate() {
        new_index[l] = m;
    }
    let mut links = Vec::with_capacity(order.len());
    for &l in &order {
        let link = &robot.links[l];
        let mut collisions = Vec::new();
        for c in &link.collision {
            let element = format!("link \"{}\" <collision>", link.name);
            collisions.push(Collision {
                origin: pose(&c.origin),
                shape: shape(&c.geometry, file, &element)?,
            });
        }
        links.push(Link {
            name: link.name.clone(),
            collisions,
        });
    }
    let mut joints = Vec::with_capacity(joint_order.len());
    for &k in &joint_order {
        let j = &robot.joints[k];
        let element = format!("joint \"{}\"", j.name);
        let kind = match j.joint_type {
            urdf_rs::JointType::Revolute => JointKind::Revolute,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            urdf_rs::JointType::Fixed => JointKind::Fixed,
            ref other => {
                return Err(Error::model(
                    file,
                    element,
                    format!(
                        "unsupported joint type {other:?}: expected revolute, prismatic or fixed"
                    ),
                ))
            }
        };
        let axis = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
        let axis = Unit::try_new(axis, 1e-12).ok_or_else(|| {
            Error::model(
                file,
                format!("{element} <axis>"),
                "expected a non-zero axis",
            )
        })?;
        let limits = match kind {
            JointKind::Fixed => None,
            _ => {
                if j.limit.lower > j.limit.upper {
                    return Err(Error::model(
                        file,
                        format!("{element} <limit>"),
                        format!(
                            "expected lower <= upper, got [{}, {}]",
                            j.limit.lower, j.limit.upper
                        ),
                    ));
                }
                Some((j.limit.lower, j.limit.upper))
            }
        };
        joints.push(Joint {
            name: j.name.clone(),
            kind,
            parent: new_index[index[j.parent.link.as_str()]],
            child: new_index[index[j.child.link.as_str()]],
            origin: pose(&j.origin),
            axis,
            limits,
        });
    }
    // End effector: the deepest link, the last one in traversal order on ties.
    let end_effector = (0..order.len())
        .max_by_key(|&m| depth[order[m]])
        .unwrap_or(0);
    RobotModel::new(robot.name.clone(), links, joints, end_effector)
        .map_err(|e| Error::model(file, "<robot>", e.to_string()))
}
