//! The journal update: what the triangulation's last operations destroyed loses its labels
//! and facets; what they created is labelled in one oracle batch and its faces' duals tested
//! in one batch.

use super::{face_key, Complex, NEW};
use crate::delaunay::{CellId, Journal, INFINITE};
use crate::domain::{Domain, DomainError};
use crate::geometry::DVec3;

impl Complex {
    /// Computes both restrictions from scratch (every cell labelled, every facet tested), as
    /// after the triangulation was built or rebuilt. [`Complex::changes`] then lists every
    /// cell and facet as new (and nothing removed).
    ///
    /// # Errors
    /// When the oracle fails; the complex is then incomplete and must not be used.
    pub fn rescan(&mut self, domain: &dyn Domain) -> Result<(), DomainError> {
        let j = self.tri.take_journal();
        self.tri.recycle_journal(j);
        self.changes.clear();
        self.ensure_side_arrays();
        self.clabel.iter_mut().for_each(|l| *l = 0);
        self.cflags.iter_mut().for_each(|f| *f = 0);
        self.facets.clear();
        self.free_facets.clear();
        self.facet_of.clear();
        self.domain_cells = 0;
        let cells: Vec<u32> = self.tri.cells().map(|c| c.0).collect();
        let hints = std::mem::replace(&mut self.hints, false);
        let r = self.label_cells(&cells, domain);
        self.hints = hints;
        r?;
        self.scan_facets(&cells, domain)?;
        self.changes.new_cells = cells;
        Ok(())
    }

    /// Lets new cells be labelled with hints from their old neighbours (after the first scan).
    pub fn enable_label_hints(&mut self) {
        self.hints = true;
    }

    /// Brings both restricted complexes up to date with the changes recorded in the
    /// triangulation's journal since the last update, and lists them in
    /// [`Complex::changes`].
    ///
    /// # Errors
    /// When the oracle fails. The complex is then inconsistent (the new cells are not all
    /// labelled) and must not be used again: drivers stop (the mesher marks itself failed).
    pub fn update(&mut self, domain: &dyn Domain) -> Result<(), DomainError> {
        self.trim_scratch();
        let j = self.tri.take_journal();
        if j.rebuilt {
            self.tri.recycle_journal(j);
            return self.rescan(domain);
        }
        self.changes.clear();
        self.ensure_side_arrays();
        self.forget_destroyed(&j);
        let mut new_cells = std::mem::take(&mut self.changes.new_cells);
        new_cells.clear();
        self.collect_created(&j, &mut new_cells);
        self.tri.recycle_journal(j);
        for &c in &new_cells {
            self.cflags[c as usize] = 0;
        }
        let r = self.label_cells(&new_cells, domain).and_then(|_| self.scan_facets(&new_cells, domain));
        self.changes.new_cells = new_cells;
        r
    }

    /// Releases scratch buffers left far larger than an update needs by a scan of the whole
    /// triangulation (the first scan or a rebuild: every cell at once), so they do not stay
    /// in the run's peak memory. Small buffers are kept (no reallocation per update).
    fn trim_scratch(&mut self) {
        fn trim<T>(v: &mut Vec<T>) {
            if v.capacity() * std::mem::size_of::<T>() > 1 << 18 && v.len() * 4 < v.capacity() {
                *v = Vec::new();
            }
        }
        trim(&mut self.new_pts);
        trim(&mut self.new_labels);
        trim(&mut self.queries);
        trim(&mut self.query_facets);
        trim(&mut self.results);
        let ch = &mut self.changes;
        trim(&mut ch.removed_cells);
        trim(&mut ch.removed_facets);
        trim(&mut ch.new_cells);
        trim(&mut ch.new_cell_centers);
        trim(&mut ch.new_facets);
    }

    /// Removes what the destroyed cells carried (labels, surface facets).
    fn forget_destroyed(&mut self, j: &Journal) {
        for &(c, v) in &j.destroyed {
            let ci = c as usize;
            self.changes.removed_cells.push(c);
            if self.clabel[ci] != 0 {
                self.domain_cells -= 1;
                self.clabel[ci] = 0;
            }
            let fl = self.cflags[ci] & 0xF;
            if fl != 0 {
                for i in 0..4 {
                    if fl & (1 << i) != 0 {
                        let key = face_key(v, i);
                        self.remove_surface_facet_key(&key);
                    }
                }
            }
            self.cflags[ci] = 0;
        }
    }

    /// The created cells that are still cells, each once, in creation order.
    fn collect_created(&mut self, j: &Journal, out: &mut Vec<u32>) {
        // A cell created and destroyed within the same journal, or created twice (an
        // in-place move after an insertion), appears more than once: keep the last.
        if j.ops <= 1 {
            // One elementary change (the common case, an insertion): its created cells are
            // distinct and alive.
            out.extend_from_slice(&j.created);
            return;
        }
        for &c in j.created.iter().rev() {
            if self.tri.is_cell(CellId(c)) && self.cflags[c as usize] & NEW == 0 {
                self.cflags[c as usize] |= NEW;
                out.push(c);
            }
        }
        out.reverse();
        for &c in out.iter() {
            self.cflags[c as usize] &= !NEW;
        }
    }

    /// Orthocenter labels of `cells` (one batch to the oracle); updates `domain_cells`.
    /// Also leaves each cell's orthocenter in `changes.new_cell_centers` (aligned with
    /// `cells`; NaN for infinite or flat cells) for the facet scan and the cell tests.
    fn label_cells(&mut self, cells: &[u32], domain: &dyn Domain) -> Result<(), DomainError> {
        self.new_pts.clear();
        let cell_cc = &mut self.changes.new_cell_centers;
        cell_cc.clear();
        let mut finite = Vec::with_capacity(cells.len());
        for &c in cells {
            let v = self.tri.cell_raw(c);
            let cc = if v.contains(&INFINITE) { None } else { self.tri.orthocenter(CellId(c)) };
            match cc {
                Some(cc) => {
                    self.new_pts.push(cc);
                    cell_cc.push(cc);
                    finite.push(c);
                }
                None => {
                    self.clabel[c as usize] = 0;
                    cell_cc.push(DVec3::NAN);
                }
            }
        }
        self.new_labels.clear();
        self.new_labels.resize(self.new_pts.len(), 0);
        if domain.uses_label_hints() && self.hints {
            // Each new cell has one face on the cavity boundary, towards an old cell (not
            // flagged NEW) whose label is known: its orthocenter is the hint.
            for &c in &finite {
                self.cflags[c as usize] |= NEW;
            }
            let bbox = domain.bbox();
            let mut known = Vec::with_capacity(finite.len());
            for &c in &finite {
                let mut hint = None;
                for i in 0..4 {
                    let (n, _) = self.tri.neighbor(CellId(c), i);
                    if self.cflags[n.0 as usize] & NEW != 0 {
                        continue;
                    }
                    if self.tri.cell_raw(n.0).contains(&INFINITE) {
                        // Outside the hull: the dual ray leaves the box (label 0).
                        if let crate::delaunay::Dual::Ray(o, d) = self.tri.dual(CellId(c), i) {
                            if let Some((_, t1)) = bbox.inflated(bbox.diagonal() * 0.01).clip_line(o, d) {
                                hint = Some((o + d * t1.max(0.0), 0));
                            }
                        }
                    } else if let Some(q) = self.tri.orthocenter(n) {
                        hint = Some((q, self.clabel[n.0 as usize]));
                    }
                    if hint.is_some() {
                        break;
                    }
                }
                // No usable neighbour (rare): a far point of the box, label 0.
                known.push(hint.unwrap_or((bbox.max + (bbox.max - bbox.min), 0)));
            }
            for &c in &finite {
                self.cflags[c as usize] &= !NEW;
            }
            domain.label_batch_near(&self.new_pts, &known, &mut self.new_labels)?;
        } else {
            domain.label_batch(&self.new_pts, &mut self.new_labels)?;
        }
        for (k, &c) in finite.iter().enumerate() {
            let l = self.new_labels[k];
            self.clabel[c as usize] = l;
            if l != 0 {
                self.domain_cells += 1;
            }
        }
        Ok(())
    }

    /// Tests the faces of `cells` for membership in `Del|S` (each face once: faces between
    /// two cells of the set are evaluated from the one with the larger id).
    fn scan_facets(&mut self, cells: &[u32], domain: &dyn Domain) -> Result<(), DomainError> {
        for &c in cells {
            self.cflags[c as usize] |= NEW;
        }
        // Position of each cell in `cells`, for its cached orthocenter.
        for (k, &c) in cells.iter().enumerate() {
            self.cell_pos[c as usize] = k as u32;
        }
        self.queries.clear();
        self.query_facets.clear();
        let bbox = domain.bbox();
        let bipolar = domain.bipolar();
        for &c in cells {
            let v = self.tri.cell_raw(c);
            for i in 0..4 {
                let (n, j) = self.tri.neighbor(CellId(c), i);
                let n = n.0;
                if self.cflags[n as usize] & NEW != 0 && n < c {
                    continue;
                }
                // Faces containing the infinite vertex are not facets of the complex.
                if (0..4).any(|k| k != i && v[k] == INFINITE) {
                    continue;
                }
                // Re-evaluated from scratch: clear both sides (an old neighbour may still
                // carry the flag of a facet the cavity replaced).
                self.cflags[c as usize] &= !(1 << i);
                self.cflags[n as usize] &= !(1 << j);
                if let Some(q) = self.dual_query(c, i, n, &bbox, bipolar) {
                    self.queries.push(q);
                    self.query_facets.push((c, i as u8));
                }
            }
        }
        for &c in cells {
            self.cflags[c as usize] &= !NEW;
        }
        let queries = std::mem::take(&mut self.queries);
        let mut results = std::mem::take(&mut self.results);
        let r = domain.intersect_segments(&queries, &mut results);
        if r.is_ok() {
            for (k, res) in results.iter().enumerate() {
                if let Some(sp) = res {
                    let (c, i) = self.query_facets[k];
                    self.add_surface_facet(c, i as usize, sp);
                }
            }
        }
        self.queries = queries;
        self.results = results;
        r
    }
}
