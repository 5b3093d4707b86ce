//! A sparse row's entries as a builder pushes them, put in column order with the repeats of a
//! column summed, as `CsrMatrix::assemble` stores them.

/// Sorts a row's entries by column, stably, by insertion: rows from the pair list come nearly
/// in column order (particles are stored in cell order, the diagonal comes last), and
/// insertion costs the entries plus the moves, where a merge sort paid for its runs and its
/// scratch on every row. A row far from sorted (more moves than `MOVES_PER_ENTRY` an entry)
/// goes to the merge sort, which gives the same order: the prefix sorted so far kept its equal
/// keys in their first order, ahead of the rest.
pub(super) fn sort_nearly_sorted(e: &mut [(u32, f64)]) {
    const MOVES_PER_ENTRY: usize = 4;
    let mut moves = 0;
    for k in 1..e.len() {
        let entry = e[k];
        if e[k - 1].0 <= entry.0 {
            continue;
        }
        // After the equal columns before it (stable), by bisection and one move of the
        // entries it passes: a row's diagonal, pushed last, passes half the row.
        let at = e[..k].partition_point(|x| x.0 <= entry.0);
        e.copy_within(at..k, at + 1);
        e[at] = entry;
        moves += k - at;
        if moves > MOVES_PER_ENTRY * e.len() {
            e.sort_by_key(|x| x.0);
            return;
        }
    }
}

/// Sums the entries of equal column that follow each other in `e` (a sorted row), in order,
/// into the first of them, moving the sums to the front; returns how many there are.
pub(super) fn sum_repeats(e: &mut [(u32, f64)]) -> usize {
    // Most rows have no repeat, or only near a wall: the entries before the first are in place.
    let Some(first) = (1..e.len()).find(|&k| e[k - 1].0 == e[k].0) else {
        return e.len();
    };
    let mut len = first;
    for k in first..e.len() {
        if e[len - 1].0 == e[k].0 {
            e[len - 1].1 += e[k].1;
        } else {
            e[len] = e[k];
            len += 1;
        }
    }
    len
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn row_sort_matches_the_stable_sort_nearly_sorted_or_not() {
        // Nearly sorted (the diagonal last), and reversed with repeats (past the move limit).
        let nearly: Vec<(u32, f64)> = (0..48u32)
            .filter(|&c| c != 20)
            .chain([20])
            .map(|c| (c, c as f64))
            .collect();
        let reversed: Vec<(u32, f64)> = (0..100u32).rev().map(|k| (k / 3, k as f64)).collect();
        for row in [nearly, reversed] {
            let mut expected = row.clone();
            expected.sort_by_key(|x| x.0);
            let mut got = row;
            sort_nearly_sorted(&mut got);
            assert_eq!(got, expected);
        }
    }

    #[test]
    fn repeats_are_summed_in_order_wherever_they_fall() {
        // Every entry moved to the front, each run summed from its first entry on.
        let reference = |e: &[(u32, f64)]| {
            let mut out: Vec<(u32, f64)> = Vec::new();
            for &(c, v) in e {
                match out.last_mut() {
                    Some(last) if last.0 == c => last.1 += v,
                    _ => out.push((c, v)),
                }
            }
            out
        };
        let rows: [&[u32]; 6] = [
            &[],
            &[4],
            &[1, 2, 3, 5],
            &[1, 1, 2, 3],
            &[0, 2, 5, 5, 5, 7, 9, 9],
            &[3, 3, 3, 3],
        ];
        for cols in rows {
            let mut e: Vec<(u32, f64)> = cols
                .iter()
                .enumerate()
                .map(|(k, &c)| (c, 0.1 + 1.0 / (3.0 + k as f64)))
                .collect();
            let expected = reference(&e);
            let len = sum_repeats(&mut e);
            let bits =
                |e: &[(u32, f64)]| e.iter().map(|&(c, v)| (c, v.to_bits())).collect::<Vec<_>>();
            assert_eq!(bits(&e[..len]), bits(&expected), "{cols:?}");
        }
    }
}
