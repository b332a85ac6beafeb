//! The registry of diagnostic codes: every code any stage reports, with its one-line meaning.
//!
//! Codes are data: a stage names a [`Code`] constant (`codes::E0201`), never a string, so a code
//! cannot be reported without being listed here. Ranges: `E0xxx` the `.snn` front end, `E1xxx`
//! the compiler (validation, placement, quantisation, profiles, lowering, rate checks), `E2xxx` the
//! ROLLS back end, `E4xxx` experiment files; `W....` are warnings. The table in
//! `docs/language.md` §12 lists the same codes with the same meanings (checked by a test).

/// A stable diagnostic code and what it means.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Code {
    /// The code as users see it, e.g. `E0201`.
    pub id: &'static str,
    /// What it means, one line (the text of the docs' table).
    pub meaning: &'static str,
}

impl Code {
    /// The code called `id`, if registered.
    pub fn find(id: &str) -> Option<Code> {
        ALL.iter().copied().find(|c| c.id == id)
    }

    /// True for a warning code (`W....`).
    pub fn is_warning(self) -> bool {
        self.id.starts_with('W')
    }
}

impl std::fmt::Display for Code {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.id)
    }
}

/// Defines one constant per code (documented by its meaning) and [`ALL`], in code order.
macro_rules! registry {
    ($($name:ident: $meaning:literal;)*) => {
        $(
            #[doc = $meaning]
            pub const $name: Code = Code {
                id: stringify!($name),
                meaning: $meaning,
            };
        )*
        /// Every registered code, sorted by id.
        pub const ALL: &[Code] = &[$($name),*];
    };
}

registry! {
    E0001: "the file is not valid UTF-8 (reported by the CLI)";
    E0100: "syntax error (unexpected token or end of file; the label lists what was expected); also an unknown item where a statement begins (`popp b[N];`: \"unknown item `popp`, did you mean `pop`?\") and a name with a non-ASCII letter";
    E0101: "nesting deeper than 64 levels (brackets or an expression tree)";
    E0102: "integer literal does not fit in 64 bits";
    E0103: "a reserved keyword used as a name";
    E0104: "unterminated block comment";
    E0200: "unknown population (with a \"did you mean\" note)";
    E0201: "duplicate population, constant or interface name";
    E0202: "unknown constant (or index variable used where none is bound)";
    E0203: "constant used before its definition";
    E0204: "parameter set twice in `params`";
    E0300: "division by zero in a constant expression";
    E0301: "arithmetic overflow";
    E0302: "negative size";
    E0303: "zero size (population, array, pool, command, bins)";
    E0305: "`min`/`max` without arguments";
    E0310: "index out of range";
    E0311: "empty range";
    E0312: "open range where both ends are needed (pins)";
    E0320: "size mismatch in a one-to-one projection (also WTA `from`)";
    E0321: "size mismatch between a relation input and the array";
    E0322: "preset read-out sizes do not fit the array";
    E0323: "relation without a row input";
    E0324: "relation without a column input";
    E0400: "weight level outside ±1..±4 (including 0)";
    E0401: "weight sign wrong for its role (e.g. `release` must inhibit)";
    E0402: "weight without a sign";
    E0403: "real weight outside 0 < |w| <= 4";
    E0500: "missing unit";
    E0501: "unknown unit";
    E0502: "unit of the wrong kind (rate vs time)";
    E0503: "rate outside 0 < r <= 10 kHz";
    E0504: "motor window outside 1 ms ..= 10 s";
    E0600: "plastic projection without a learning gate";
    E0601: "inhibitory plastic weight";
    E0700: "sensor without a target population";
    E0701: "sensor bins count differs from the target size";
    E0702: "empty sensor value range";
    E0703: "indexed command size differs from a target's size";
    E0704: "motor output counts no neuron";
    E0705: "empty motor clamp range";
    E0706: "negative virtual synapse row";
    E0707: "sensor range end beyond ±10⁶";
    E0708: "motor gain, offset or clamp end beyond ±2³¹";
    E0800: "unknown leak setting (not `tau1`/`tau2`)";
    E0801: "pin count differs from the population size";
    E0802: "a setting given twice";
    E1000: "internal IR inconsistency (hand-built networks only)";
    E1001: "more neurons than the target (every population with its count)";
    E1003: "a (pre, post) pair twice with different weights on one array";
    E1004: "the same (pre, post) pair both excitatory and inhibitory";
    E1005: "more distinct input streams on a neuron than its virtual rows";
    E1006: "plastic projection on a target without a plastic array";
    E1007: "inhibitory plastic projection on an excitatory-only array";
    E1008: "fan-in above the array's limit";
    E1009: "pin out of range";
    E1010: "pin size differs from the population";
    E1011: "overlapping pins";
    E1012: "leak select on a target without per-neuron time constants";
    E1013: "weight level outside the target's levels (or a zero or non-finite real weight)";
    E1014: "input rate not finite and positive";
    E1015: "a requested virtual row (`row k` on a sensor) beyond the target's rows";
    E1016: "two streams onto one neuron asking for the same row";
    E1020: "profile for a different neuron count";
    E1021: "pin on a neuron the profile flags hot or dead";
    E1022: "not enough usable free neurons (the note gives the number of flagged neurons)";
    E1030: "the target's level currents are not a base plus branches (not a power of two levels)";
    E1031: "real weight beyond the target's largest level current";
    E1050: "TOML syntax error (at the parser's position)";
    E1051: "unknown key (in the file, `[protocol]` or a neuron entry)";
    E1052: "missing key";
    E1053: "wrong type (e.g. `hot = \"yes\"`)";
    E1054: "rate not finite, negative or above 10⁶ Hz (`nan`, `inf`, `-5.0`, `1e300`), or a protocol value not positive or above its bound";
    E1055: "unsupported `format`";
    E1056: "`bias_hash` not 64 hex digits";
    E1057: "neuron id not an integer in `0..entries`";
    E1058: "duplicate neuron id (with the first entry as secondary label)";
    E1059: "entry count differs from the target's neuron count";
    E1060: "`synapse` is not `virtual-exc-K` with K below the target's virtual excitatory rows (ROLLS: 0..3)";
    E1061: "every usable (neither hot nor dead) neuron's rate is 0 Hz";
    E1100: "unknown population (lowering a hand-built AST)";
    E1101: "unknown leak setting (lowering)";
    E1102: "pin range that is not a range of physical neurons";
    E1103: "size mismatch between a projection, WTA group, relation, sensor or command and its population";
    E1104: "read-out index outside its output population";
    E1105: "sensor or command without values, or a virtual row that is not a row index";
    E1106: "more neurons than the IR can hold (2^20, at the largest population)";
    E1107: "a projection that would expand to more than 2^24 synapses";
    E1110: "no drive lets a `gate active` inverter fire, obey its gate and silence its source (at the gate)";
    E2001: "every logical neuron on a physical neuron 0..256, no two on the same one";
    E2002: "non-plastic levels within ±1..4 and of the synapse's sign; plastic synapses excitatory with an initial state";
    E2003: "no array cell written twice with different values (identical repeats are merged by validation)";
    E2004: "every input route on a virtual row inside the address map (512..516 exc, 516..520 inh)";
    E2005: "unknown `params` name (at the param's span; the note lists the known names)";
    E2006: "a param in the wrong unit";
    E2007: "a param value that is not physical (negative, not finite, zero time) or has no bias code";
    E2008: "a param that names a level-current bias set by weight quantisation";
    E2009: "internal: the emitted image fails validation, or quantisation has the wrong branch count";
    E2010: "plastic projections ask for different weights (ROLLS has one potentiated weight, `PA_WHIDN_N`)";
    E2011: "a command stimulates its routes at different rates (the host plays one rate per command)";
    E2012: "a plastic weight is written and `params` sets `PA_WHIDN_N` too (at the param; the weight is the second location)";
    E4001: "an experiment file on its own is invalid (syntax, keys, units, ranges, order of events)";
    E4002: "an experiment file does not fit the chip image (commands, values, goal, sensor without motor tap, robot keys in an open-loop run)";
    W1032: "warning: a real weight realised more than 25 % off its level";
    W1040: "warning: a drive (tonic setting, sensor, command; each value on its own) leaves neurons it excites predicted silent, or so close to threshold that mismatch silences some on a real chip; the help names a row and rate that fire";
    W1041: "warning: a drive fires neurons it excites at 90 % or more of the refractory limit";
    W1042: "warning: a `gate silent(P)` is predicted not to silence its source: one gate neuron at its weakest predicted rate leaves a source neuron firing (and learning) under one of its drives (at the gate)";
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_sorted_unique_and_well_formed() {
        for w in ALL.windows(2) {
            assert!(w[0].id < w[1].id, "{} before {}", w[0].id, w[1].id);
        }
        for c in ALL {
            let (kind, digits) = c.id.split_at(1);
            assert!(kind == "E" || kind == "W", "{}", c.id);
            assert!(
                digits.len() == 4 && digits.bytes().all(|b| b.is_ascii_digit()),
                "{}",
                c.id
            );
            assert!(
                !c.meaning.is_empty() && !c.meaning.contains('\n'),
                "{}",
                c.id
            );
        }
        assert_eq!(Code::find("E0201"), Some(E0201));
        assert_eq!(Code::find("E9999"), None);
    }
}
