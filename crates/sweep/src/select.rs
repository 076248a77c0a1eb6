//! Choosing realizations of a plan: `--shard K/N` (round robin in plan order, so every
//! process that runs the same sweep file splits it the same way) and `--only FILTER`.

use crate::cli::Selection;
use crate::plan::{Plan, Realization};
use anyhow::{anyhow, bail};

/// The realizations `sel` picks, in plan order.
pub fn select<'a>(plan: &'a Plan, sel: &Selection) -> anyhow::Result<Vec<&'a Realization>> {
    let mut out: Vec<&Realization> = match &sel.shard {
        Some(s) => {
            let (k, n) = parse_shard(s)?;
            plan.shard(k, n)
        }
        None => plan.realizations.iter().collect(),
    };
    if let Some(filter) = &sel.only {
        let terms = parse_filter(filter)?;
        // A filter that picks nothing from the whole plan is a typo, not an empty shard.
        for t in &terms {
            if !plan.realizations.iter().any(|r| t.matches(r)) {
                bail!(
                    "invalid --only = {filter}: {} matches no realization of sweep '{}'{}",
                    t.text(),
                    plan.name,
                    t.choices(plan)
                );
            }
        }
        if !plan.realizations.iter().any(|r| terms.iter().all(|t| t.matches(r))) {
            bail!("invalid --only = {filter}: no realization of sweep '{}' matches all of its terms", plan.name);
        }
        out.retain(|r| terms.iter().all(|t| t.matches(r)));
    }
    Ok(out)
}

/// Parses `K/N` with `1 <= K <= N`.
pub fn parse_shard(s: &str) -> anyhow::Result<(usize, usize)> {
    let bad = || anyhow!("invalid --shard = {s}: expected K/N with 1 <= K <= N, e.g. 2/8");
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    if k == 0 || n == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

enum Term {
    Field(String, String),
    Substring(String),
}

impl Term {
    /// The term as written (trimmed).
    fn text(&self) -> String {
        match self {
            Term::Substring(s) => format!("'{s}'"),
            Term::Field(k, v) => format!("{k}={v}"),
        }
    }

    /// The values the term's field takes in `plan`, for the message (in plan order).
    fn choices(&self, plan: &Plan) -> String {
        let Term::Field(k, _) = self else { return " (as a part of any id)".into() };
        let mut seen: Vec<String> = Vec::new();
        for r in &plan.realizations {
            let v = match k.as_str() {
                "powder" => r.powder.clone(),
                "shape" => r.shape.word().to_string(),
                "case" => r.case.clone(),
                "pressure" => r.pressure.clone(),
                "group" => r.group.clone(),
                _ => r.replica.to_string(),
            };
            if !seen.contains(&v) {
                seen.push(v);
            }
        }
        let more = if seen.len() > 12 { format!(", ... ({} in all)", seen.len()) } else { String::new() };
        seen.truncate(12);
        format!(" (its {k} values: {}{more})", seen.join(", "))
    }

    fn matches(&self, r: &Realization) -> bool {
        match self {
            Term::Substring(s) => r.id.contains(s.as_str()),
            Term::Field(k, v) => match k.as_str() {
                "powder" => &r.powder == v,
                "shape" => r.shape.word() == v,
                "case" => &r.case == v,
                "pressure" => &r.pressure == v,
                "group" => &r.group == v,
                "replica" => v.parse::<u32>().is_ok_and(|x| x == r.replica),
                _ => false,
            },
        }
    }
}

fn parse_filter(filter: &str) -> anyhow::Result<Vec<Term>> {
    let mut terms = Vec::new();
    for t in filter.split(',').map(str::trim).filter(|t| !t.is_empty()) {
        match t.split_once('=') {
            Some((k, v)) => {
                let k = k.trim();
                if !["powder", "shape", "case", "pressure", "group", "replica"].contains(&k) {
                    bail!("invalid --only = {filter}: unknown field '{k}' (use powder, shape, case, pressure, group or replica, or an id substring)");
                }
                terms.push(Term::Field(k.to_string(), v.trim().to_string()));
            }
            None => terms.push(Term::Substring(t.to_string())),
        }
    }
    if terms.is_empty() {
        bail!("invalid --only = '{filter}': no term (give e.g. powder=fine, or leave --only out to take every realization)");
    }
    Ok(terms)
}
