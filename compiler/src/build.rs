//! Constructors that keep the IR invariants by construction: lowering and hand-built test
//! networks add items only through these, so neuron numbering (invariant 1) and the plastic
//! state rule (invariant 3) always hold.

use snn_lang::Span;

use crate::arena::Handle;
use crate::ir::{
    ArrayKind, InputId, InputRoute, InputSource, Network, Neuron, NeuronId, PlasticState, Polarity,
    PopId, PopRole, Population, Projection, ProjectionId, ProjectionKind, Shape, Synapse,
    SynapseId, Weight,
};

impl Network {
    /// An empty network.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a population of `shape` with its neurons (default settings, no pin).
    pub fn add_population(
        &mut self,
        name: impl Into<String>,
        shape: Shape,
        span: Span,
        role: PopRole,
    ) -> PopId {
        let first = NeuronId::from_index(self.neurons.len());
        let pop = self.populations.push(Population {
            name: name.into(),
            shape,
            span,
            first,
            settings: Default::default(),
            pin: None,
            role,
        });
        for index in 0..shape.len() {
            self.neurons.push(Neuron { pop, index });
        }
        pop
    }

    /// Neuron `index` (row-major) of `pop`, or `None` if out of range.
    pub fn neuron(&self, pop: PopId, index: u32) -> Option<NeuronId> {
        let p = self.populations.get(pop)?;
        (index < p.len()).then(|| NeuronId::from_index(p.first.index() + index as usize))
    }

    /// Adds a projection (a group of synapses from one construct).
    pub fn add_projection(
        &mut self,
        name: impl Into<String>,
        span: Span,
        kind: ProjectionKind,
    ) -> ProjectionId {
        self.projections.push(Projection {
            name: name.into(),
            span,
            kind,
        })
    }

    /// Adds a synapse on the static array.
    pub fn connect(
        &mut self,
        pre: NeuronId,
        post: NeuronId,
        weight: Weight,
        projection: ProjectionId,
    ) -> SynapseId {
        self.synapses.push(Synapse {
            pre,
            post,
            array: ArrayKind::Static,
            weight,
            plastic_init: None,
            projection,
        })
    }

    /// Adds a synapse on the plastic array, starting in `init`.
    pub fn connect_plastic(
        &mut self,
        pre: NeuronId,
        post: NeuronId,
        weight: Weight,
        init: PlasticState,
        projection: ProjectionId,
    ) -> SynapseId {
        self.synapses.push(Synapse {
            pre,
            post,
            array: ArrayKind::Plastic,
            weight,
            plastic_init: Some(init),
            projection,
        })
    }

    /// Adds an external input route.
    pub fn add_input(
        &mut self,
        source: InputSource,
        target: NeuronId,
        polarity: Polarity,
        rate_hz: f64,
        span: Span,
    ) -> InputId {
        self.inputs.push(InputRoute {
            source,
            target,
            polarity,
            rate_hz,
            row: None,
            span,
        })
    }

    /// Total number of neurons.
    pub fn neuron_count(&self) -> u32 {
        self.neurons.len() as u32
    }
}
