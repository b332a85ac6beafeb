//! The network as a graph: populations are nodes, projections edges (one per projection, source
//! population, target population and sign), built with `petgraph` from the IR's synapses.
//!
//! It answers the questions that are about connectivity rather than single synapses: which
//! populations form separate sub-networks ([`NetGraph::components`]), which populations excite
//! each other in a loop with no inhibition on the way ([`NetGraph::excitatory_loops`], a runaway
//! risk), how many synapses join two populations (the traffic a split across cores would cut),
//! and the Graphviz picture of `snn compile --emit dot` ([`NetGraph::to_dot`]).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use petgraph::algo::tarjan_scc;
use petgraph::graph::{DiGraph, NodeIndex};
use petgraph::unionfind::UnionFind;
use petgraph::visit::EdgeRef;

use crate::arena::Handle;
use crate::ir::{Network, Polarity, PopId, PopRole, ProjectionId, Weight};

/// One projection's synapses from one population to another, of one sign.
#[derive(Clone, Debug, PartialEq)]
pub struct Edge {
    /// The projection that made them.
    pub projection: ProjectionId,
    /// Excitatory or inhibitory.
    pub polarity: Polarity,
    /// Number of synapses.
    pub synapses: usize,
    /// The weight of the first of them (a projection writes one weight per sign).
    pub weight: Weight,
    /// True for synapses of the plastic array.
    pub plastic: bool,
}

/// The population graph of a [`Network`]; node `i` is population `pop{i}`.
#[derive(Clone, Debug)]
pub struct NetGraph {
    graph: DiGraph<PopId, Edge>,
}

impl NetGraph {
    /// Builds the graph: edges in order of (projection, source, target, sign).
    pub fn new(net: &Network) -> NetGraph {
        let mut graph = DiGraph::with_capacity(net.populations.len(), net.projections.len());
        for (id, _) in net.populations.iter() {
            graph.add_node(id);
        }
        let mut edges: BTreeMap<(ProjectionId, PopId, PopId, Polarity), Edge> = BTreeMap::new();
        for (_, s) in net.synapses.iter() {
            let (Some(pre), Some(post)) = (net.neurons.get(s.pre), net.neurons.get(s.post)) else {
                continue;
            };
            let polarity = if s.weight.is_inhibitory() {
                Polarity::Inh
            } else {
                Polarity::Exc
            };
            edges
                .entry((s.projection, pre.pop, post.pop, polarity))
                .or_insert(Edge {
                    projection: s.projection,
                    polarity,
                    synapses: 0,
                    weight: s.weight,
                    plastic: s.plastic_init.is_some(),
                })
                .synapses += 1;
        }
        for ((_, from, to, _), e) in edges {
            graph.add_edge(node(from), node(to), e);
        }
        NetGraph { graph }
    }

    /// The underlying `petgraph` graph (node weights are population handles).
    pub fn graph(&self) -> &DiGraph<PopId, Edge> {
        &self.graph
    }

    /// The edges as (source, target, edge), in build order.
    pub fn edges(&self) -> impl Iterator<Item = (PopId, PopId, &Edge)> {
        self.graph
            .edge_references()
            .map(|e| (self.graph[e.source()], self.graph[e.target()], e.weight()))
    }

    /// Synapses from `from` onto `to`, over every projection and sign.
    pub fn synapses_between(&self, from: PopId, to: PopId) -> usize {
        self.graph
            .edges_connecting(node(from), node(to))
            .map(|e| e.weight().synapses)
            .sum()
    }

    /// The weakly connected components (ignoring direction), each sorted, ordered by their
    /// first population.
    pub fn components(&self) -> Vec<Vec<PopId>> {
        let mut uf = UnionFind::<usize>::new(self.graph.node_count());
        for e in self.graph.edge_references() {
            uf.union(e.source().index(), e.target().index());
        }
        let mut by_root: BTreeMap<usize, Vec<PopId>> = BTreeMap::new();
        for n in self.graph.node_indices() {
            by_root
                .entry(uf.find(n.index()))
                .or_default()
                .push(self.graph[n]);
        }
        let mut out: Vec<Vec<PopId>> = by_root.into_values().collect();
        out.sort();
        out
    }

    /// Sets of populations that excite one another in a loop through excitatory edges only
    /// (a strongly connected set of two or more, or one exciting itself), each sorted, in
    /// order of their first population.
    pub fn excitatory_loops(&self) -> Vec<Vec<PopId>> {
        let exc = self.graph.filter_map(
            |_, &p| Some(p),
            |_, e| (e.polarity == Polarity::Exc).then_some(()),
        );
        let mut out: Vec<Vec<PopId>> = tarjan_scc(&exc)
            .into_iter()
            .filter(|scc| scc.len() > 1 || exc.contains_edge(scc[0], scc[0]))
            .map(|scc| {
                let mut pops: Vec<PopId> = scc.into_iter().map(|n| exc[n]).collect();
                pops.sort();
                pops
            })
            .collect();
        out.sort();
        out
    }

    /// The graph in Graphviz `dot` syntax: populations by name (size in brackets; compiler-made
    /// ones dashed), one arrow per edge labelled with its projection, weight and synapse count;
    /// excitatory arrows end in a head, inhibitory ones in a bar. Deterministic: populations
    /// and edges in IR order.
    pub fn to_dot(&self, net: &Network) -> String {
        let mut out = String::from("digraph network {\n    node [shape=box];\n");
        for n in self.graph.node_indices() {
            let Some(p) = net.populations.get(self.graph[n]) else {
                continue;
            };
            let style = match p.role {
                PopRole::Regular => "",
                PopRole::Auxiliary(_) => ", style=dashed",
            };
            let label = format!("{}{}", p.name, p.shape);
            let _ = writeln!(
                out,
                "    {} [label={}{style}];",
                quote(&p.name),
                quote(&label)
            );
        }
        for e in self.graph.edge_references() {
            let (Some(from), Some(to)) = (
                net.populations.get(self.graph[e.source()]),
                net.populations.get(self.graph[e.target()]),
            ) else {
                continue;
            };
            let d = e.weight();
            let name = net
                .projections
                .get(d.projection)
                .map_or(String::new(), |p| p.name.clone());
            let weight = match d.weight {
                Weight::Level(l) => format!("{l:+}"),
                Weight::Real(w) => format!("{w:+}"),
            };
            let plastic = if d.plastic { " plastic" } else { "" };
            let label = format!("{name}\n{weight}{plastic} x{}", d.synapses);
            let head = match d.polarity {
                Polarity::Exc => "normal",
                Polarity::Inh => "tee",
            };
            let _ = writeln!(
                out,
                "    {} -> {} [label={}, arrowhead={head}];",
                quote(&from.name),
                quote(&to.name),
                quote(&label)
            );
        }
        out.push_str("}\n");
        out
    }
}

fn node(p: PopId) -> NodeIndex {
    NodeIndex::new(p.index())
}

/// A dot string literal: quotes and backslashes escaped, line breaks as `\n`.
fn quote(s: &str) -> String {
    let mut q = String::with_capacity(s.len() + 2);
    q.push('"');
    for c in s.chars() {
        match c {
            '"' => q.push_str("\\\""),
            '\\' => q.push_str("\\\\"),
            '\n' => q.push_str("\\n"),
            c => q.push(c),
        }
    }
    q.push('"');
    q
}

#[cfg(test)]
mod tests {
    use super::*;

    fn net(src: &str) -> Network {
        let file = snn_lang::parse(src).expect("parses");
        crate::lower::lower(&file).expect("lowers")
    }

    fn names(net: &Network, sets: &[Vec<PopId>]) -> Vec<Vec<String>> {
        sets.iter()
            .map(|s| s.iter().map(|&p| net.populations[p].name.clone()).collect())
            .collect()
    }

    #[test]
    fn components_and_excitatory_loops() {
        let n = net("pop a[2];\npop b[2];\npop c[1];\npop d[1];\npop e[1];\n\
                     connect a -> b one_to_one +2;\nconnect b -> a all +1;\n\
                     connect c -> d all +1;\nconnect d -> c all -1;\n\
                     connect e -> e all +1;\n");
        let g = NetGraph::new(&n);
        assert_eq!(
            names(&n, &g.components()),
            [vec!["a", "b"], vec!["c", "d"], vec!["e"]]
        );
        // c <-> d has an inhibitory leg: no runaway loop.
        assert_eq!(
            names(&n, &g.excitatory_loops()),
            [vec!["a", "b"], vec!["e"]]
        );
        let (a, b) = (PopId::from_index(0), PopId::from_index(1));
        assert_eq!(g.synapses_between(a, b), 2);
        assert_eq!(g.synapses_between(b, a), 4);
    }

    #[test]
    fn dot_names_populations_and_marks_signs() {
        let n = net("pop a[1];\npop b[1];\nconnect a -> b all -3;\n");
        let dot = NetGraph::new(&n).to_dot(&n);
        assert!(dot.starts_with("digraph network {\n"), "{dot}");
        assert!(dot.contains("\"a\" [label=\"a[1]\"];"), "{dot}");
        assert!(dot.contains("\"a\" -> \"b\" [label="), "{dot}");
        assert!(dot.contains("arrowhead=tee"), "{dot}");
        assert_eq!(quote("a\"b\\c\nd"), "\"a\\\"b\\\\c\\nd\"");
    }
}
