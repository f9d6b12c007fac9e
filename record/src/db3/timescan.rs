//! The direct scan in time order: a file whose rows are not in time order
//! in id order, read straight from its pages all the same. The timestamp
//! index is walked forwards (its keys give the rowids in time order) and
//! each row is found in the table's b-tree by its rowid (the last few table
//! leaves found are kept, so that rows of a few streams read in turn rarely
//! descend from the root), then decoded as the direct scan in id order
//! decodes it ([`FastScan::cell`]). Anything unusual ends the walk, and
//! SQLite reads on from the last row given, in time order (`timed.rs`).

use super::*;

/// Table leaves remembered (rows of this many streams read in turn find
/// their leaf without a descent).
const LEAVES: usize = 8;

/// Where the walk in time order is; see the module doc.
pub(super) struct TimeScan {
    /// The timestamp index's root, until the walk starts.
    root: Option<u32>,
    /// Index pages on the way down: (page, next step), a leaf's step its
    /// next cell, an interior page's 2k its child k (k = its cell count:
    /// the right-most child) and 2k + 1 its key k.
    stack: Vec<(u32, u32)>,
    /// Index pages entered, bounded by the file's page count (no cycles).
    entered: u32,
    /// The largest index key kept on its page.
    max_local: usize,
    /// The table's root page.
    table: u32,
    /// Table leaves found lately: (page, first rowid, last rowid).
    leaves: [(u32, i64, i64); LEAVES],
    next_leaf: usize,
}

impl TimeScan {
    pub(super) fn new(scan: &FastScan, index_root: u32, table_root: u32) -> TimeScan {
        TimeScan {
            root: Some(index_root),
            stack: Vec::new(),
            entered: 0,
            max_local: max_local(scan.usable),
            table: table_root,
            leaves: [(0, 0, -1); LEAVES],
            next_leaf: 0,
        }
    }

    /// The next rowid in time order, `None` at the end of the index.
    fn next_rowid(&mut self, scan: &FastScan) -> std::result::Result<Option<i64>, &'static str> {
        loop {
            let Some(top) = self.stack.last_mut() else {
                let Some(root) = self.root.take() else { return Ok(None) };
                self.enter(scan, root)?;
                continue;
            };
            let (page, step) = *top;
            top.1 += 1;
            let p = scan.page(page);
            let cells = be16(p, 3) as u32;
            if p[0] == 0x0a {
                if step >= cells {
                    self.stack.pop();
                    continue;
                }
                let at = be16(p, 8 + 2 * step as usize);
                return Ok(Some(match plain_rowid(p, at) {
                    Some(r) => r,
                    None => key_rowid(p, at, self.max_local)?,
                }));
            }
            if step > 2 * cells {
                self.stack.pop();
                continue;
            }
            let k = (step / 2) as usize;
            let at = if k < cells as usize { be16(p, 12 + 2 * k) } else { 0 };
            if k < cells as usize && at + 4 > p.len() {
                return Err("interior cell out of its page");
            }
            if step % 2 == 1 {
                return Ok(Some(key_rowid(p, at + 4, self.max_local)?));
            }
            let child = if k < cells as usize { be32(p, at) } else { be32(p, 8) };
            self.enter(scan, child)?;
        }
    }

    /// Go down to index page `n`.
    fn enter(&mut self, scan: &FastScan, n: u32) -> std::result::Result<(), &'static str> {
        if n < 2 || n > scan.pages {
            return Err("index child page out of the file");
        }
        self.entered += 1;
        if self.entered > scan.pages || self.stack.len() >= MAX_DEPTH {
            return Err("index pages entered twice");
        }
        let p = scan.page(n);
        let cells = be16(p, 3);
        match p[0] {
            0x0a if 8 + 2 * cells <= p.len() => {}
            0x02 if 12 + 2 * cells <= p.len() => {}
            _ => return Err("not an index b-tree page"),
        }
        self.stack.push((n, 0));
        Ok(())
    }

    /// The table leaf and cell that hold `rowid`: (page, cell, cells).
    fn find(&mut self, scan: &FastScan, rowid: i64) -> std::result::Result<(u32, usize, usize), &'static str> {
        if let Some(&(page, _, _)) = self.leaves.iter().find(|&&(_, lo, hi)| lo <= rowid && rowid <= hi) {
            return leaf_cell(scan.page(page), rowid).map(|(k, cells)| (page, k, cells));
        }
        let mut n = self.table;
        for _ in 0..MAX_DEPTH {
            if n < 2 || n > scan.pages {
                return Err("table child page out of the file");
            }
            let p = scan.page(n);
            let cells = be16(p, 3);
            match p[0] {
                0x05 if 12 + 2 * cells <= p.len() => {
                    // The first cell whose key is at or past the rowid: its
                    // left child holds it; past them all, the right-most.
                    let (mut lo, mut hi) = (0, cells);
                    while lo < hi {
                        let mid = (lo + hi) / 2;
                        let at = be16(p, 12 + 2 * mid);
                        let key = p.get(at + 4..).and_then(varint).ok_or("table interior cell cut")?.0 as i64;
                        if key < rowid { lo = mid + 1 } else { hi = mid }
                    }
                    n = if lo < cells {
                        let at = be16(p, 12 + 2 * lo);
                        p.get(at..at + 4).map(|_| be32(p, at)).ok_or("table interior cell cut")?
                    } else {
                        be32(p, 8)
                    };
                }
                0x0d if 8 + 2 * cells <= p.len() && cells > 0 => {
                    let (first, last) = (leaf_rowid(p, 0)?, leaf_rowid(p, cells - 1)?);
                    self.leaves[self.next_leaf] = (n, first, last);
                    self.next_leaf = (self.next_leaf + 1) % LEAVES;
                    return leaf_cell(p, rowid).map(|(k, cells)| (n, k, cells));
                }
                _ => return Err("not a table b-tree page"),
            }
        }
        Err("table b-tree too deep")
    }
}

/// The rowid of cell `k` of a table leaf.
fn leaf_rowid(p: &[u8], k: usize) -> std::result::Result<i64, &'static str> {
    const CUT: &str = "table leaf cell cut";
    let at = be16(p, 8 + 2 * k);
    let (_, a) = p.get(at..).and_then(varint).ok_or(CUT)?;
    Ok(p.get(at + a..).and_then(varint).ok_or(CUT)?.0 as i64)
}

/// The cell of a table leaf that holds `rowid` (cells are in rowid order),
/// and the leaf's cell count.
fn leaf_cell(p: &[u8], rowid: i64) -> std::result::Result<(usize, usize), &'static str> {
    let cells = be16(p, 3);
    let (mut lo, mut hi) = (0, cells);
    while lo < hi {
        let mid = (lo + hi) / 2;
        match leaf_rowid(p, mid)?.cmp(&rowid) {
            std::cmp::Ordering::Less => lo = mid + 1,
            std::cmp::Ordering::Greater => hi = mid,
            std::cmp::Ordering::Equal => return Ok((mid, cells)),
        }
    }
    Err("the index names a row the table does not hold")
}

impl FastScan {
    /// One step of the walk in time order (see the module doc); out of
    /// line, beside the scan in id order inlined into `next_raw`.
    #[inline(never)]
    pub(super) fn next_by_time(&mut self, overflow: &mut Vec<u8>) -> Fast {
        let Some(mut walk) = self.by_time.take() else {
            return Fast::Surprise("no walk in time order");
        };
        let step = match walk.next_rowid(self).and_then(|r| r.map(|rowid| walk.find(self, rowid).map(|at| (rowid, at))).transpose()) {
            Ok(None) => Fast::End,
            Ok(Some((rowid, (page, k, cells)))) => {
                // Rows come in time order, not id order.
                self.last_id = None;
                match self.cell(page, k, cells, overflow) {
                    Fast::Row { id, .. } if id != rowid => Fast::Surprise("the table's row has another rowid"),
                    other => other,
                }
            }
            Err(what) => Fast::Surprise(what),
        };
        self.by_time = Some(walk);
        step
    }
}
