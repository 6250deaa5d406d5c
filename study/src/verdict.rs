//! A verdict the study states, and only when its numbers support it.

/// What the numbers say of a claim.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Verdict {
    /// Holds in the setting it was measured in.
    Holds,
    /// The numbers contradict it.
    Fails,
    /// The numbers cannot tell (an interval that contains parity, too few samples).
    Inconclusive,
}

impl Verdict {
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::Fails => "fails",
            Verdict::Inconclusive => "inconclusive",
        }
    }
}
