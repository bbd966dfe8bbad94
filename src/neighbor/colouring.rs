//! Colours of the cells for updates that go pair by pair (crate-private): the pairs a cell's
//! particles list reach only that cell and the cells after it, so two cells whose reaches
//! share no cell share no particle, and their pairs may be updated at the same time.

use super::CellList;
use crate::space::Space;

/// The most colours: a cell that finds all of them taken goes into the last, whose cells are
/// updated one after another.
const COLOURS: usize = 128;

/// The cells grouped by colour: no two cells of a colour other than the last reach a common
/// cell. The colours follow from the cells alone (a greedy colouring in cell order), not from
/// the threads.
#[derive(Debug, Clone, Default)]
pub(crate) struct CellColouring {
    /// The cells, colour after colour, each colour's in cell order.
    cells: Vec<u32>,
    /// `cells[start[c]..start[c + 1]]` are the cells of colour `c`.
    start: Vec<u32>,
    colour_of: Vec<u8>,
    /// For each cell, the colours of the cells that reach it so far.
    taken: Vec<u128>,
    /// Scratch of the sort by colour: the next free place of each colour.
    next: Vec<u32>,
    /// The grid the colours were found for, and whether a sheared boundary shifts its rows
    /// (they are then found again at every binning).
    grid: Option<[usize; 3]>,
}

impl CellColouring {
    /// Colours the cells of `cells` (again only where the grid changed or the box is sheared).
    pub(crate) fn colour<S: Space>(&mut self, cells: &CellList<S>) {
        let grid = cells.cells_per_axis();
        if self.grid == Some(grid) && !cells.sheared {
            return;
        }
        self.grid = Some(grid);
        let count = cells.cell_count();
        self.taken.clear();
        self.taken.resize(count, 0);
        self.colour_of.clear();
        for cell in 0..count {
            let mut taken = self.taken[cell];
            cells.for_each_forward_run(cell, |first, last| {
                taken |= self.taken[first..=last].iter().fold(0, |a, &b| a | b);
            });
            let colour = (!taken).trailing_zeros().min(COLOURS as u32 - 1);
            let bit = 1u128 << colour;
            self.taken[cell] |= bit;
            cells.for_each_forward_run(cell, |first, last| {
                self.taken[first..=last].iter_mut().for_each(|t| *t |= bit);
            });
            self.colour_of.push(colour as u8);
        }
        // A counting sort by colour, stable so that each colour's cells stay in cell order.
        self.start.clear();
        self.start.resize(COLOURS + 1, 0);
        for &c in &self.colour_of {
            self.start[c as usize + 1] += 1;
        }
        for c in 0..COLOURS {
            self.start[c + 1] += self.start[c];
        }
        self.cells.resize(count, 0);
        self.next.clone_from(&self.start);
        for (cell, &c) in self.colour_of.iter().enumerate() {
            let next = &mut self.next[c as usize];
            self.cells[*next as usize] = cell as u32;
            *next += 1;
        }
    }

    /// The cells of each colour, colour after colour, and whether the colour's cells may be
    /// updated at the same time (all but the last colour's).
    pub(crate) fn colours(&self) -> impl Iterator<Item = (&[u32], bool)> {
        (0..COLOURS).filter_map(|c| {
            let cells = &self.cells[self.start[c] as usize..self.start[c + 1] as usize];
            (!cells.is_empty()).then_some((cells, c + 1 < COLOURS))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::PeriodicBox;
    use crate::space::{D2, D3};

    /// The cells a cell's pairs reach: its own and those after it.
    fn reach<S: Space>(cells: &CellList<S>, cell: usize) -> Vec<usize> {
        let mut reached = vec![cell];
        cells.for_each_forward_run(cell, |first, last| reached.extend(first..=last));
        reached
    }

    /// Every cell has one colour, and no two cells of a colour (but the last) reach a
    /// common cell: checked against every pair of cells.
    fn check<S: Space>(cells: &CellList<S>) -> usize {
        let mut colouring = CellColouring::default();
        colouring.colour(cells);
        let mut seen = vec![0; cells.cell_count()];
        let mut colours = 0;
        for (members, parallel) in colouring.colours() {
            colours += 1;
            members.iter().for_each(|&c| seen[c as usize] += 1);
            if !parallel {
                continue;
            }
            for (k, &a) in members.iter().enumerate() {
                let ra = reach(cells, a as usize);
                for &b in &members[k + 1..] {
                    let rb = reach(cells, b as usize);
                    assert!(
                        ra.iter().all(|c| !rb.contains(c)),
                        "cells {a} and {b} share a colour and a cell"
                    );
                }
            }
        }
        assert!(seen.iter().all(|&n| n == 1));
        colours
    }

    #[test]
    fn cells_of_a_colour_reach_no_common_cell() {
        // Even and odd cell counts per axis, one and two cells per cutoff.
        for (edge, cutoff) in [(8.0, 1.0), (7.0, 1.0), (5.0, 1.3), (6.0, 0.5)] {
            let b2 = PeriodicBox::<D2>::cubic(edge).unwrap();
            let mut cells = CellList::new(&b2, cutoff).unwrap();
            cells.set_subdivision(if cutoff < 1.0 { 2 } else { 1 });
            // Far from the last, serial, colour.
            let colours = check(&cells);
            assert!(colours < COLOURS / 2, "{colours} colours in 2D");
            let b3 = PeriodicBox::<D3>::cubic(edge).unwrap();
            let mut cells = CellList::new(&b3, cutoff).unwrap();
            cells.set_subdivision(1);
            let colours = check(&cells);
            assert!(colours < COLOURS / 2, "{colours} colours in 3D");
        }
    }

    #[test]
    fn sheared_rows_are_coloured_by_their_shifted_reach() {
        let mut b = PeriodicBox::<D2>::cubic(9.0)
            .unwrap()
            .with_shear_rate(0.1)
            .unwrap();
        b.advance_shear(13.7);
        let mut cells = CellList::new(&b, 1.0).unwrap();
        let positions = [glam::DVec2::new(1.0, 1.0)];
        cells.bin(&b, &positions);
        check(&cells);
    }
}
