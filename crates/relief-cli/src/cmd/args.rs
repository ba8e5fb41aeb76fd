//! Argument types more than one subcommand takes.

use relief_field::Edge;

/// `--edge`: the rule for reads past the border (clamp, wrap or mirror: relief-field's names,
/// which scene files use too).
pub fn edge_arg(name: &str) -> Result<Edge, String> {
    Edge::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = Edge::ALL.iter().map(|e| e.name()).collect();
        format!("`{name}` is not one of {}", names.join(", "))
    })
}
