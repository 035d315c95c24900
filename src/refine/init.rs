//! Initialization: the probed surface points, the protecting balls of sharp features, the
//! initial triangulation and its restricted complex.

use super::{protect, verify, FeatureCounts, MeshError, Mesher, Phase};
use crate::complex::{Complex, DIM_CORNER, DIM_CURVE, DIM_SURFACE};
use crate::delaunay::VertexId;
use crate::error::TriangulationError;
use crate::geometry::DVec3;
use crate::warning::{Warning, WarningKind};

impl Mesher {
    pub(super) fn initialize(&mut self) -> Result<(), MeshError> {
        let bbox = self.domain.bbox();
        let spacing = self.criteria.spacing_hint(&bbox);
        let init = self.domain.initialize(spacing, self.options.seed)?;
        self.probe_volumes = init.probe_volumes;
        let pts = init.points;
        let mut points: Vec<DVec3> = pts.iter().map(|s| s.point).collect();
        points.extend(self.options.initial_points.iter().copied());
        if points.len() < 4 {
            return Err(self.no_surface());
        }
        // Protecting balls for sharp features: weighted points, and the surface points that
        // are not inside one.
        if let (Some(g), Some(f @ crate::criteria::SizingField::Function(_))) = (&self.options.features, &self.criteria.edge_size) {
            // A sizing function's values along the features, checked where the balls go.
            for p in g.corners.iter().chain(g.curves.iter().flat_map(|c| c.points.iter())) {
                if let Err(e) = f.try_at(*p, 0, "edge_size") {
                    return Err(self.fail(MeshError::Criteria(e)));
                }
            }
        }
        let protection = self.options.features.as_ref().filter(|g| !g.is_empty()).map(|g| {
            let diag = bbox.diagonal();
            let min_size = self.criteria.edge_min_size.unwrap_or(1e-5 * diag);
            let edge_size = self
                .criteria
                .edge_size
                .clone()
                .unwrap_or(crate::criteria::SizingField::Constant(spacing));
            protect::protect_bounded(g, &edge_size, self.criteria.edge_distance.as_ref(), min_size, self.options.max_memory_mb)
        });
        let protection = protection.transpose()?;
        let mut weights = None;
        let first_ball = if let Some(pr) = &protection {
            self.warnings.extend(pr.warnings.iter().map(|w| Warning::new(WarningKind::Protection, w.clone())));
            self.protection_near_miss = pr.near_miss.clone();
            let balls = &pr.balls;
            points.retain(|&p| !inside_any_ball(balls, p, 1.2));
            let n = points.len();
            let mut w = vec![0.0; n];
            for b in balls {
                points.push(b.center);
                w.push(b.radius * b.radius);
            }
            weights = Some(w);
            n
        } else {
            points.len()
        };
        let mut tri = protect::triangulate_bounded(&points, weights.as_deref(), self.options.seed)?;
        if !tri.is_3d() {
            return Err(self.no_surface());
        }
        tri.enable_locate_grid(bbox.min, bbox.max);
        let mut cx = Complex::new(tri, DIM_SURFACE, self.options.surface_only);
        cx.set_patch_base(self.domain.max_patch_id());
        if let Some(pr) = &protection {
            let g = self.options.features.as_ref().expect("features");
            for (i, b) in pr.balls.iter().enumerate() {
                let v = (first_ball + i) as u32;
                if !cx.triangulation().is_vertex(VertexId(v)) {
                    return Err(MeshError::Triangulation(TriangulationError::NotAVertex { vertex: v }));
                }
                match b.feature {
                    protect::Feature::Corner(k) => cx.set_vertex_dimension(v, DIM_CORNER, k as i32),
                    protect::Feature::Curve(k, _) => cx.set_vertex_dimension(v, DIM_CURVE, k as i32),
                }
            }
            let mut edges = 0;
            for (a, b, k) in pr.edges() {
                cx.add_feature_edge(first_ball as u32 + a, first_ball as u32 + b, k as i32 + 1);
                edges += 1;
            }
            let corners = g.corners.len();
            self.feature_counts = FeatureCounts { corners, polylines: g.curves.len(), feature_edges: edges, balls: pr.balls.len() };
        }
        // Labels of every cell, then the facet scan.
        cx.rescan(self.domain.as_ref())?;
        cx.enable_label_hints();
        if cx.num_surface_facets() == 0 {
            // Refinement only ever starts from restricted facets: with none, the result
            // would be an empty mesh.
            return Err(self.no_surface());
        }
        if let Some(m) = self.options.max_vertices {
            let n = cx.triangulation().num_vertices();
            if n >= m {
                self.warnings.push(Warning::new(WarningKind::SizeEstimate, verify::budget_below_initial(n, m)));
            }
        }
        self.complex = Some(cx);
        self.queue_changes()?;
        self.phase = Phase::Surface;
        self.check_initial_memory()
    }
}

/// Is `p` within `factor` times the radius of one of the balls (brute force: used once, on
/// the initial points)?
fn inside_any_ball(balls: &[protect::Ball], p: DVec3, factor: f64) -> bool {
    balls.iter().any(|b| (b.center - p).length() < factor * b.radius)
}
