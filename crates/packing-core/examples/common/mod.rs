//! What the timing examples share: a preset (`POWDER CASE [std|press]`) from the command line.

use packing_core::{Case, ModelParams, Powder, RunSpec};

/// The command line's arguments, and the spec of the preset its first three name (the
/// defaults where they are missing): the paper's parameters, with `press` the paper's p = 1.
pub struct Preset {
    pub args: Vec<String>,
    pub powder: String,
    pub case: String,
    pub mode: String,
    pub spec: RunSpec,
}

impl Preset {
    pub fn from_args(powder: &str, case: &str) -> Self {
        let args: Vec<String> = std::env::args().skip(1).collect();
        let arg = |k: usize, default: &str| args.get(k).cloned().unwrap_or_else(|| default.to_string());
        let (powder, case, mode) = (arg(0, powder), arg(1, case), arg(2, "std"));
        let mut params = ModelParams::default();
        if mode == "press" {
            params.pressure = Some([1.0, 1.0, 1.0]);
        }
        let spec = RunSpec {
            params,
            powder: Powder::builtin(&powder).expect("a built-in powder"),
            case: Case::builtin(&case).expect("a case I to VI"),
        };
        Preset { args, powder, case, mode, spec }
    }

    /// Argument `k` (after the preset's three), or `default`.
    pub fn arg(&self, k: usize, default: &str) -> String {
        self.args.get(k).cloned().unwrap_or_else(|| default.to_string())
    }
}
