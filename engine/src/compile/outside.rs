//! Stage: the outside flood fill. From outside the world box, flood through portals into every
//! leaf that is not sealed (sealing solid or sky). If the flood reaches a leaf holding an
//! entity, the map leaks: the compile stops with the entity, the leak's coordinates and a
//! pointfile (the path from the entity to the void through portal centres, as Quake tools write
//! `NAME.pts`). Otherwise every leaf reached is outside and becomes solid, and so, as qbsp fills
//! it, does open space that no entity can reach (a sealed room without an entity, a pocket
//! inside the brushes). Entry point: [`flood`].

use std::collections::VecDeque;
use std::time::Instant;

use glam::DVec3;

use super::brushes::PlaneSet;
use super::bsp3d::Tree;
use super::portals3d::{PortalSide, Portals};
use crate::source::map3d::Map3D;

/// A leak: which entity, where the map opens to the void, and the path out.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Leak {
    pub entity: usize,
    pub classname: String,
    pub origin: DVec3,
    /// Where the path leaves the brushes' bounds: the hole to look for.
    pub opening: DVec3,
    /// From the entity (inside) to a point beyond the world box (outside).
    pub path: Vec<DVec3>,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct OutsideStats {
    pub outside_leaves: usize,
    pub time_ms: f64,
}

/// Flood from outside; `Err` on a leak. On success returns which leaves are outside.
pub(crate) fn flood(
    tree: &Tree,
    planes: &PlaneSet,
    portals: &Portals,
    map: &Map3D,
) -> (Result<Vec<bool>, Leak>, OutsideStats) {
    let t0 = Instant::now();
    let n = tree.leaves.len();
    let mut outside = vec![false; n];
    // How each leaf was first reached (for the path back).
    let mut via: Vec<Option<u32>> = vec![None; n];
    let mut queue = VecDeque::new();
    let passable = |l: u32| !tree.leaves[l as usize].sealing;
    for (pid, p) in portals.portals.iter().enumerate() {
        if let [PortalSide::Leaf(l), PortalSide::Outside] | [PortalSide::Outside, PortalSide::Leaf(l)] = p.sides {
            if passable(l) && !outside[l as usize] {
                outside[l as usize] = true;
                via[l as usize] = Some(pid as u32);
                queue.push_back(l);
            }
        }
    }
    while let Some(l) = queue.pop_front() {
        for &pid in &portals.leaf_portals[l as usize] {
            let p = &portals.portals[pid as usize];
            let other = if p.sides[0] == PortalSide::Leaf(l) { p.sides[1] } else { p.sides[0] };
            let PortalSide::Leaf(o) = other else { continue };
            if passable(o) && !outside[o as usize] {
                outside[o as usize] = true;
                via[o as usize] = Some(pid);
                queue.push_back(o);
            }
        }
    }
    // Any entity in a reached leaf? The player start first, then the rest in map order.
    let mut order: Vec<usize> = (1..map.entities.len()).filter(|&i| map.entities[i].origin.is_some()).collect();
    order.sort_by_key(|&i| !map.entities[i].classname.starts_with("info_player_start"));
    for i in order {
        let e = &map.entities[i];
        let Some(o) = e.origin else { continue };
        let leaf = tree.point_leaf(planes, o);
        if !outside[leaf as usize] || tree.leaves[leaf as usize].sealing {
            continue;
        }
        // Walk back from the entity's leaf to the outside. The map opens where the path leaves
        // the last leaf lying within the brushes' bounds (leaves of the void around the map reach
        // the world box beyond them).
        let inner = tree.bounds.expanded(0.5);
        let within = |l: u32| {
            portals.leaf_portals[l as usize]
                .iter()
                .flat_map(|&pid| &portals.portals[pid as usize].winding.points)
                .all(|&q| inner.contains(q))
        };
        let mut path = vec![o];
        let mut l = leaf;
        let mut opening = o;
        for _ in 0..n {
            let Some(pid) = via[l as usize] else { break };
            let p = &portals.portals[pid as usize];
            let c = p.winding.center();
            if within(l) {
                opening = c;
            }
            path.push(c);
            let other = if p.sides[0] == PortalSide::Leaf(l) { p.sides[1] } else { p.sides[0] };
            match other {
                PortalSide::Leaf(o2) => l = o2,
                _ => {
                    // One step beyond the world box, so the last point is outside.
                    let dir = (c - portals.world.center()).normalize_or_zero();
                    path.push(c + dir * 64.0);
                    break;
                }
            }
        }
        let stats = OutsideStats { outside_leaves: 0, time_ms: t0.elapsed().as_secs_f64() * 1e3 };
        return (Err(Leak { entity: i, classname: e.classname.clone(), origin: o, opening, path }), stats);
    }
    // As qbsp's fill: open space no entity can reach (a closed room without an entity, a sealed
    // pocket inside the brushes) is filled too, so its faces are not built. Unless no entity
    // stands in open space at all (qbsp: "no entities in empty space"), when nothing is filled.
    let mut reached = vec![false; n];
    let mut queue: VecDeque<u32> = map.entities[1..]
        .iter()
        .filter_map(|e| e.origin)
        .map(|o| tree.point_leaf(planes, o))
        .filter(|&l| passable(l))
        .collect();
    for &l in &queue {
        reached[l as usize] = true;
    }
    if !queue.is_empty() {
        while let Some(l) = queue.pop_front() {
            for &pid in &portals.leaf_portals[l as usize] {
                let p = &portals.portals[pid as usize];
                let other = if p.sides[0] == PortalSide::Leaf(l) { p.sides[1] } else { p.sides[0] };
                if let PortalSide::Leaf(o) = other {
                    if passable(o) && !reached[o as usize] {
                        reached[o as usize] = true;
                        queue.push_back(o);
                    }
                }
            }
        }
        for (l, out) in outside.iter_mut().enumerate() {
            if !reached[l] && passable(l as u32) {
                *out = true;
            }
        }
    }
    let stats = OutsideStats {
        outside_leaves: outside.iter().filter(|&&x| x).count(),
        time_ms: t0.elapsed().as_secs_f64() * 1e3,
    };
    (Ok(outside), stats)
}

/// Entities (by index) whose origin lies inside a sealing brush, not merely on its surface. Any
/// entity in solid takes no part in the flood (as in id's qbsp, where a point on a plane is on
/// its back, solid, side); an item standing on the floor is on a plane and is not worth a
/// warning, one buried in a wall is.
pub(crate) fn entities_in_solid(tree: &Tree, planes: &PlaneSet, map: &Map3D) -> Vec<usize> {
    let solid = |o, back| tree.leaves[tree.point_leaf_on_plane(planes, o, back) as usize].sealing;
    (1..map.entities.len())
        .filter(|&i| map.entities[i].origin.is_some_and(|o| solid(o, true) && solid(o, false)))
        .collect()
}

/// The pointfile text: one point per line, as Quake tools write `NAME.pts`.
#[must_use]
pub(crate) fn pointfile(leak: &Leak) -> String {
    let mut s = String::new();
    for p in &leak.path {
        s.push_str(&format!("{} {} {}\n", p.x, p.y, p.z));
    }
    s
}

/// Read a pointfile (`x y z` per line). Errors name the line.
pub fn parse_pointfile(text: &str) -> Result<Vec<DVec3>, String> {
    let mut pts = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let v: Vec<f64> = line
            .split_whitespace()
            .map(str::parse::<f64>)
            .collect::<Result<_, _>>()
            .map_err(|e| format!("line {}: {e}", i + 1))?;
        if v.len() != 3 || v.iter().any(|x| !x.is_finite() || x.abs() > 1e7) {
            return Err(format!("line {}: expected three finite coordinates, got {line:?}", i + 1));
        }
        pts.push(DVec3::new(v[0], v[1], v[2]));
    }
    if pts.len() < 2 {
        return Err("a pointfile needs at least two points".into());
    }
    Ok(pts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pointfiles_read_back_and_bad_ones_name_the_line() {
        let leak = Leak {
            entity: 1,
            classname: "info_player_start".into(),
            origin: DVec3::ZERO,
            opening: DVec3::X,
            path: vec![DVec3::ZERO, DVec3::new(1.5, -2.0, 3.25)],
        };
        assert_eq!(parse_pointfile(&pointfile(&leak)).unwrap(), leak.path);
        assert!(parse_pointfile("0 0 0\n1 2\n").unwrap_err().starts_with("line 2"));
        assert!(parse_pointfile("0 0 0\n1 x 2\n").unwrap_err().starts_with("line 2"));
        assert!(parse_pointfile("0 0 0\n").is_err());
    }
}
