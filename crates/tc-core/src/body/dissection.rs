//! Nested dissection of a symmetric pattern by level structures: a
//! fill-reducing order for the interior of a body whose contact DOFs are
//! ordered last ([`super::ordering`]).
//!
//! With the contact set eliminated last, every interior column carries in L
//! the contact DOFs it reaches through the columns eliminated before it. AMD
//! on a long strip (a contact edge refined to thousands of pairs) sweeps the
//! strip from one end, so the front drags every contact DOF passed so far:
//! nnz(L) ~ m²·t for m contact DOFs and a strip t DOFs thick (a 2000 × 6 Q8
//! strip: 219 M). Dissection bounds it: a separator S splits the graph into
//! A and B with no edge between them; A and B are ordered first (recursively),
//! S after them, so a column of A reaches only A's contact DOFs, and each
//! level of the recursion adds about |S|·m: nnz(L) ~ m·t·log(m/t).
//!
//! The separator is a level of a breadth-first level structure from a
//! pseudo-peripheral node (George & Liu, 1981): every edge joins equal or
//! adjacent levels, so the median level separates the lower from the upper
//! ones; its nodes with no neighbour above it move below it. Parts up to
//! [`LEAF`] nodes are ordered by AMD.

use faer::sparse::{SymbolicSparseColMat, SymbolicSparseColMatRef};

/// Parts up to this many nodes are not dissected further.
pub const LEAF: usize = 256;

/// A nested-dissection order (`fwd[new] = old`) of the symmetric pattern `a`
/// (one triangle or both); `amd` orders a leaf's pattern.
pub fn order(
    a: SymbolicSparseColMatRef<'_, usize>,
    amd: &dyn Fn(SymbolicSparseColMatRef<'_, usize>) -> Result<Vec<usize>, String>,
) -> Result<Vec<usize>, String> {
    let n = a.nrows();
    let mut adj: Vec<Vec<usize>> = vec![Vec::new(); n];
    for j in 0..n {
        for &i in &a.row_idx()[a.col_range(j)] {
            if i != j {
                adj[i].push(j);
                adj[j].push(i);
            }
        }
    }
    for l in &mut adj {
        l.sort_unstable();
        l.dedup();
    }
    let mut work = Work { adj, stamp: vec![0; n], visit: vec![0; n], level: vec![0; n], next: 0 };
    let mut out = Vec::with_capacity(n);
    let mut todo = vec![Task::Part((0..n).collect())];
    // an explicit stack: a part is replaced by (A, B, S) in that order
    while let Some(t) = todo.pop() {
        match t {
            Task::Emit(s) => out.extend(s),
            Task::Part(nodes) if nodes.len() <= LEAF => {
                let local = work.restrict(&nodes);
                out.extend(amd(local.as_ref())?.into_iter().map(|k| nodes[k]));
            }
            Task::Part(nodes) => match work.split(&nodes) {
                Split::Components(first, rest) => {
                    todo.push(Task::Part(rest));
                    todo.push(Task::Part(first));
                }
                Split::Separated(lo, hi, sep) => {
                    todo.push(Task::Emit(sep));
                    todo.push(Task::Part(hi));
                    todo.push(Task::Part(lo));
                }
                Split::None => {
                    let local = work.restrict(&nodes);
                    out.extend(amd(local.as_ref())?.into_iter().map(|k| nodes[k]));
                }
            },
        }
    }
    Ok(out)
}

enum Task {
    Part(Vec<usize>),
    Emit(Vec<usize>),
}

enum Split {
    /// A connected component and the rest of the part.
    Components(Vec<usize>, Vec<usize>),
    /// Below the separator, above it, the separator.
    Separated(Vec<usize>, Vec<usize>, Vec<usize>),
    /// Too few levels to separate.
    None,
}

struct Work {
    adj: Vec<Vec<usize>>,
    /// `stamp[v] == id`: v belongs to the set of mark `id`.
    stamp: Vec<usize>,
    /// `visit[v] == k`: v reached by breadth-first search k.
    visit: Vec<usize>,
    level: Vec<usize>,
    next: usize,
}

impl Work {
    fn mark(&mut self, nodes: &[usize]) -> usize {
        self.next += 1;
        for &v in nodes {
            self.stamp[v] = self.next;
        }
        self.next
    }

    /// Breadth-first levels from `root` within the set `id` (in
    /// `self.level`): the nodes in visiting order and the number of levels.
    fn bfs(&mut self, root: usize, id: usize) -> (Vec<usize>, usize) {
        self.next += 1;
        let seen = self.next;
        let mut order = vec![root];
        self.visit[root] = seen;
        self.level[root] = 0;
        let mut head = 0;
        while head < order.len() {
            let v = order[head];
            head += 1;
            for k in 0..self.adj[v].len() {
                let w = self.adj[v][k];
                if self.stamp[w] == id && self.visit[w] != seen {
                    self.visit[w] = seen;
                    self.level[w] = self.level[v] + 1;
                    order.push(w);
                }
            }
        }
        let levels = order.last().map_or(0, |&v| self.level[v] + 1);
        (order, levels)
    }

    fn split(&mut self, nodes: &[usize]) -> Split {
        let id = self.mark(nodes);
        let (first, _) = self.bfs(nodes[0], id);
        if first.len() < nodes.len() {
            let id2 = self.mark(&first);
            let rest: Vec<usize> = nodes.iter().copied().filter(|&v| self.stamp[v] != id2).collect();
            return Split::Components(first, rest);
        }
        // a pseudo-peripheral root: the last node reached, twice
        let (mut order, mut levels) = self.bfs(*first.last().unwrap_or(&nodes[0]), id);
        for _ in 0..2 {
            let far = *order.last().unwrap_or(&nodes[0]);
            let (o, l) = self.bfs(far, id);
            if l <= levels {
                break;
            }
            (order, levels) = (o, l);
        }
        if levels < 3 {
            return Split::None;
        }
        // the median level, kept off the ends
        let mut count = vec![0usize; levels];
        for &v in &order {
            count[self.level[v]] += 1;
        }
        let (mut cum, mut median) = (0, 1);
        for (l, c) in count.iter().enumerate() {
            cum += c;
            if 2 * cum >= nodes.len() {
                median = l;
                break;
            }
        }
        let median = median.clamp(1, levels - 2);
        let (mut lo, mut hi, mut sep) = (Vec::new(), Vec::new(), Vec::new());
        for &v in &order {
            let l = self.level[v];
            if l < median {
                lo.push(v);
            } else if l > median {
                hi.push(v);
            } else if self.adj[v].iter().any(|&w| self.stamp[w] == id && self.level[w] == median + 1) {
                sep.push(v);
            } else {
                lo.push(v); // nothing above it: it separates nothing
            }
        }
        if sep.is_empty() || hi.is_empty() {
            return Split::None;
        }
        Split::Separated(lo, hi, sep)
    }

    /// The pattern of the set `nodes` (local indices, both triangles).
    fn restrict(&mut self, nodes: &[usize]) -> SymbolicSparseColMat<usize> {
        let id = self.mark(nodes);
        let mut local = std::collections::HashMap::with_capacity(nodes.len());
        for (k, &v) in nodes.iter().enumerate() {
            local.insert(v, k);
        }
        let (mut ptr, mut row) = (Vec::with_capacity(nodes.len() + 1), Vec::new());
        ptr.push(0);
        for &v in nodes {
            row.push(local[&v]);
            row.extend(self.adj[v].iter().filter(|&&w| self.stamp[w] == id).map(|w| local[w]));
            ptr.push(row.len());
        }
        SymbolicSparseColMat::new_unsorted_checked(nodes.len(), nodes.len(), ptr, None, row)
    }
}
