//! What failed behind a table or a figure: how many realizations of its
//! groups are recorded, how many failed (no pile, or no count), how many
//! responses of settled piles failed, and the first error, so the report
//! says "k of n realization(s) failed (first error: ...)" where a table
//! would be and under every table that leaves failures out.

use super::data::Group;

/// The failures among some groups of a study.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Failures {
    /// Realizations the spec has in the groups.
    pub expected: usize,
    /// Realizations recorded.
    pub records: usize,
    /// Recorded with an error of their own (settling or counting): no
    /// pile, or no count.
    pub failed: usize,
    /// Responses of settled piles that failed (a singular $K$, ...).
    pub failed_responses: usize,
    /// The first failed realization (lowest index) and its error,
    /// `KEY: error`.
    pub first: Option<String>,
    /// The first failed response (lowest index), `KEY: response: error`.
    pub first_response: Option<String>,
}

impl Failures {
    /// The failures of `groups` (each counted once, however often listed).
    pub fn of<'g, 'a: 'g>(groups: impl IntoIterator<Item = &'g Group<'a>>) -> Failures {
        let mut f = Failures::default();
        let mut seen: Vec<*const Group> = Vec::new();
        let mut first: Option<(usize, String)> = None;
        let mut first_response: Option<(usize, String)> = None;
        for g in groups {
            if seen.contains(&(g as *const Group)) {
                continue;
            }
            seen.push(g);
            f.expected += g.points.len() * g.ensemble.seeds as usize;
            for p in &g.points {
                for r in &p.records {
                    f.records += 1;
                    if let Some(e) = &r.error {
                        f.failed += 1;
                        if first.as_ref().is_none_or(|x| r.index < x.0) {
                            first = Some((r.index, format!("{}: {e}", r.key)));
                        }
                        continue;
                    }
                    for x in &r.responses {
                        if let Some(e) = &x.error {
                            f.failed_responses += 1;
                            if first_response.as_ref().is_none_or(|x| r.index < x.0) {
                                first_response =
                                    Some((r.index, format!("{}: response: {e}", r.key)));
                            }
                        }
                    }
                }
            }
        }
        f.first = first.map(|x| x.1);
        f.first_response = first_response.map(|x| x.1);
        f
    }

    /// Why there is nothing to show: "k of n realization(s) failed (first
    /// error: ...)", the failed responses, the realizations not recorded
    /// yet.
    pub fn no_data(&self) -> String {
        let mut parts = Vec::new();
        if self.failed > 0 {
            parts.push(format!(
                "{} of {} realization(s) failed",
                self.failed, self.records
            ));
        }
        if self.failed_responses > 0 {
            parts.push(format!(
                "{} response(s) of settled piles failed",
                self.failed_responses
            ));
        }
        let missing = self.expected.saturating_sub(self.records);
        if missing > 0 {
            parts.push(format!(
                "{missing} of {} realization(s) not recorded yet",
                self.expected
            ));
        }
        if parts.is_empty() {
            return "the records hold none".into();
        }
        let mut s = parts.join(", ");
        if let Some(e) = self.first.as_ref().or(self.first_response.as_ref()) {
            s.push_str(&format!(" (first error: {e})"));
        }
        s
    }

    /// The sentence under a table (or in a caption) that leaves failures
    /// out, or `None` if nothing failed: how many of the recorded
    /// realizations failed, so how many it is made of, and (with
    /// `responses`, for a table of responses) the failed responses.
    pub fn left_out(&self, responses: bool) -> Option<String> {
        let r = if responses { self.failed_responses } else { 0 };
        if self.failed + r == 0 {
            return None;
        }
        let mut s = format!(
            "{} of the {} realization(s) recorded failed and are left out",
            self.failed, self.records
        );
        if r > 0 {
            s.push_str(&format!(", and {r} response(s) of settled piles"));
        }
        let first = if self.failed > 0 {
            self.first.as_ref()
        } else {
            self.first_response.as_ref()
        };
        if let Some(e) = first {
            s.push_str(&format!(" (first error: {e})"));
        }
        if r > 0 {
            s.push_str("; the rest are averaged (the piles column counts them)");
        } else {
            s.push_str(&format!(
                "; the other {} are averaged",
                self.records - self.failed
            ));
        }
        Some(s)
    }
}
