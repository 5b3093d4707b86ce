//! When the PPE may keep its multigrid hierarchy from one step to the next.

/// A kept hierarchy may serve again while it has not slowed the solve by more than this many
/// iterations against the solve that built it.
const KEPT_HIERARCHY_EXTRA_ITERATIONS: usize = 2;

/// The history of the multigrid hierarchy the PPE solver holds: building one costs about as
/// much as the solve itself (half of it at 7,000 unknowns), and the PPE changes little from one
/// step to the next, so a hierarchy serves `solver.multigrid_reuse` consecutive steps, as long
/// as its rows stand for the same particles (no reordering, no particle lost) and it keeps the
/// iterations near those of the step that built it.
#[derive(Default, Debug)]
pub struct HierarchyAge {
    /// The particle of every row when it was built.
    rows: Vec<u32>,
    /// Solves it has served (0: none held, or forgotten).
    uses: usize,
    /// Iterations of the solve that built it, and of the latest.
    first_iterations: usize,
    last_iterations: usize,
}

impl HierarchyAge {
    /// Whatever the next rows: none held, served its steps, or slowed the solve.
    pub fn spent(&self, reuse: usize) -> bool {
        self.uses == 0
            || self.uses >= reuse
            || self.last_iterations > self.first_iterations + KEPT_HIERARCHY_EXTRA_ITERATIONS
    }

    pub fn may_serve(&self, rows: &[u32], reuse: usize) -> bool {
        !self.spent(reuse) && self.rows == rows
    }

    pub fn forget(&mut self) {
        self.uses = 0;
    }

    pub fn record(&mut self, rows: &[u32], reused: bool, iterations: usize) {
        if reused {
            self.uses += 1;
        } else {
            self.rows.clear();
            self.rows.extend_from_slice(rows);
            self.uses = 1;
            self.first_iterations = iterations;
        }
        self.last_iterations = iterations;
    }
}

#[cfg(test)]
mod tests {
    use super::HierarchyAge;

    #[test]
    fn a_hierarchy_serves_the_same_rows_for_a_few_steps_while_it_keeps_the_iterations() {
        let rows = [3, 1, 2];
        let mut age = HierarchyAge::default();
        assert!(!age.may_serve(&rows, 5), "none built yet");
        age.record(&rows, false, 8);
        for _ in 0..3 {
            assert!(age.may_serve(&rows, 5));
            age.record(&rows, true, 9);
        }
        assert!(age.may_serve(&rows, 5));
        age.record(&rows, true, 8);
        assert!(!age.may_serve(&rows, 5), "served five steps");
        assert!(!HierarchyAge::default().may_serve(&rows, 1));

        age.record(&rows, false, 8);
        assert!(!age.may_serve(&[3, 2, 1], 5), "rows reordered");
        age.record(&rows, true, 11);
        assert!(
            !age.may_serve(&rows, 5),
            "three iterations more than the first"
        );
        age.record(&rows, false, 8);
        age.forget();
        assert!(!age.may_serve(&rows, 5), "forgotten");
    }
}
