//! A* over Lozano-Perez regions (report section 4; DESIGN 6): see the parent module's docs.

use std::collections::{BinaryHeap, HashMap};

use super::lattice::Lattice;
use super::{Open, Rate};

/// The best way found to a region: cost, the region before it, the waypoints entering it.
type Reached = (f64, Option<usize>, Vec<Vec<f64>>);

/// A region: a maximal free run `[lo, hi]` along the last axis of one slice.
#[derive(Clone, Debug)]
struct Region {
    slice: Vec<usize>,
    lo: usize,
    hi: usize,
}

/// The maximal free runs `[lo, hi]` along the last axis of `slice`.
pub(super) fn runs<W: Send>(lat: &mut Lattice<W>, slice: &[usize]) -> Vec<(usize, usize)> {
    let last = lat.axes.len() - 1;
    let n = lat.axes[last].nodes;
    let mut c = slice.to_vec();
    c.push(0);
    let mut out = Vec::new();
    let mut open: Option<usize> = None;
    for i in 0..n {
        c[last] = i;
        let f = lat.is_free(&c);
        match (f, open) {
            (true, None) => open = Some(i),
            (false, Some(lo)) => {
                out.push((lo, i - 1));
                open = None;
            }
            _ => {}
        }
    }
    if let Some(lo) = open {
        out.push((lo, n - 1));
    }
    out
}

struct RegionGraph {
    regions: Vec<Region>,
    by_slice: HashMap<Vec<usize>, Vec<usize>>,
}

impl RegionGraph {
    fn slice_regions<W: Send>(&mut self, lat: &mut Lattice<W>, slice: &[usize]) -> Vec<usize> {
        if let Some(v) = self.by_slice.get(slice) {
            return v.clone();
        }
        let ids: Vec<usize> = runs(lat, slice)
            .into_iter()
            .map(|(lo, hi)| {
                self.regions.push(Region {
                    slice: slice.to_vec(),
                    lo,
                    hi,
                });
                lat.stats.regions += 1;
                self.regions.len() - 1
            })
            .collect();
        self.by_slice.insert(slice.to_vec(), ids.clone());
        ids
    }
}

fn point<W: Send>(lat: &Lattice<W>, slice: &[usize], last: f64) -> Vec<f64> {
    let mut p: Vec<f64> = slice
        .iter()
        .zip(lat.axes)
        .map(|(i, a)| a.value(*i))
        .collect();
    p.push(last);
    p
}

/// The waypoints of the path A* found to region `id`: from `start`, each region's entry
/// waypoints in turn, to `goal`.
fn walk_back<W: Send>(
    lat: &Lattice<W>,
    best: &HashMap<usize, Reached>,
    id: usize,
    start: &[f64],
    goal: &[f64],
) -> Vec<Vec<f64>> {
    let mut chain = vec![id];
    let mut cur = id;
    while let Some((_, Some(p), _)) = best.get(&cur) {
        chain.push(*p);
        cur = *p;
    }
    chain.reverse();
    let mut pts = vec![start.to_vec()];
    for r in chain {
        pts.extend(best[&r].2.iter().cloned());
    }
    pts.push(goal.to_vec());
    pts.dedup_by(|a, b| lat.dist(a, b) < 1e-12);
    pts
}

/// A* over the regions from node `s` (the point `start`) to node `g` (`goal`): the waypoints.
pub(super) fn astar<W: Send>(
    lat: &mut Lattice<W>,
    s: &[usize],
    g: &[usize],
    start: &[f64],
    goal: &[f64],
    rate: &mut Rate,
) -> Option<Vec<Vec<f64>>> {
    let last = lat.axes.len() - 1;
    let mut rates: HashMap<usize, f64> = HashMap::new();
    let lax = lat.axes[last].clone();
    let mid = |r: &Region| lax.value(r.lo) + 0.5 * (lax.value(r.hi) - lax.value(r.lo));
    let mut graph = RegionGraph {
        regions: Vec::new(),
        by_slice: HashMap::new(),
    };
    let find = |graph: &mut RegionGraph, lat: &mut Lattice<W>, c: &[usize]| -> Option<usize> {
        graph
            .slice_regions(lat, &c[..last])
            .into_iter()
            .find(|&r| graph.regions[r].lo <= c[last] && c[last] <= graph.regions[r].hi)
    };
    let rs = find(&mut graph, lat, s)?;
    let rg = find(&mut graph, lat, g)?;
    let kernel = |graph: &RegionGraph, lat: &Lattice<W>, r: usize| {
        let reg = &graph.regions[r];
        point(lat, &reg.slice, mid(reg))
    };
    // g-costs run from the start point; the path to a region ends at its kernel.
    let mut best: HashMap<usize, Reached> = HashMap::new();
    let ks = kernel(&graph, lat, rs);
    let g0 = lat.dist(start, &ks);
    best.insert(rs, (g0, None, vec![ks.clone()]));
    let mut heap = BinaryHeap::new();
    heap.push(Open {
        f: g0 + lat.dist(&ks, goal),
        g: g0,
        id: rs,
    });
    let mut closed: HashMap<usize, ()> = HashMap::new();
    while let Some(Open { g: gc, id, .. }) = heap.pop() {
        if lat.out_of_time {
            return None;
        }
        if closed.contains_key(&id) {
            continue;
        }
        closed.insert(id, ());
        lat.stats.expansions += 1;
        if id == rg {
            return Some(walk_back(lat, &best, id, start, goal));
        }
        let reg = graph.regions[id].clone();
        let kc = kernel(&graph, lat, id);
        let fresh: Vec<Vec<usize>> = (0..last)
            .flat_map(|axis| [-1i64, 1].map(|dir| lat.neighbor(&reg.slice, axis, dir)))
            .flatten()
            .filter(|ns| !graph.by_slice.contains_key(ns))
            .collect();
        lat.prefetch(&fresh);
        for axis in 0..last {
            for dir in [-1i64, 1] {
                let Some(ns) = lat.neighbor(&reg.slice, axis, dir) else {
                    continue;
                };
                for nr in graph.slice_regions(lat, &ns) {
                    let n = graph.regions[nr].clone();
                    let (lo, hi) = (reg.lo.max(n.lo), reg.hi.min(n.hi));
                    if lo > hi || closed.contains_key(&nr) {
                        continue;
                    }
                    let m = lax.value(lo) + 0.5 * (lax.value(hi) - lax.value(lo));
                    let pa = point(lat, &reg.slice, m);
                    let pb = point(lat, &ns, m);
                    let kn = kernel(&graph, lat, nr);
                    let r = *rates.entry(nr).or_insert_with(|| rate(&kn).max(0.0));
                    let len = lat.dist(&kc, &pa) + lat.dist(&pa, &pb) + lat.dist(&pb, &kn);
                    let cost = gc + len * (1.0 + r);
                    if best.get(&nr).is_none_or(|b| cost < b.0) {
                        let h = lat.dist(&kn, goal);
                        best.insert(nr, (cost, Some(id), vec![pa, pb, kn]));
                        heap.push(Open {
                            f: cost + h,
                            g: cost,
                            id: nr,
                        });
                    }
                }
            }
        }
    }
    None
}
