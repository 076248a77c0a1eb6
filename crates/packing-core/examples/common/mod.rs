//! What the timing examples share: a preset (`POWDER CASE [std|press]`) from the command line.

use packing_core::analysis::{Shells, PAPER_SHELL_WIDTH};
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

    /// The paper's shells up to argument `k` as `r_max` (domain units), or up to `L/2` when
    /// it is missing or `half`.
    pub fn shells(&self, k: usize) -> Shells {
        match self.arg(k, "half").as_str() {
            "half" => Shells::new(PAPER_SHELL_WIDTH, self.spec.params.domain),
            r => {
                let r: f64 = r.parse().expect("R_MAX: a distance or half");
                assert!(r >= PAPER_SHELL_WIDTH && r <= 0.5 * self.spec.params.domain, "R_MAX in [Δr, L/2]");
                Shells::up_to(PAPER_SHELL_WIDTH, r)
            }
        }
    }
}
