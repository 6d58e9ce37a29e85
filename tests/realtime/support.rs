//! Helpers of the real-time tests.

/// Whether `ticks` at 200 Hz match a mission of `span_s` plus the smooth moves a `fly --json` report's events
/// name (their durations are in the text, to 0.1 s: within 20 ticks).
pub fn ticks_match_json(ticks: u64, span_s: f64, report: &serde_json::Value) -> bool {
    let bridges_s: f64 = report["events"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|e| e["event"] == "smooth_move")
        .filter_map(|e| {
            e["text"]
                .as_str()?
                .rsplit(" over ")
                .next()?
                .trim_end_matches(" s")
                .parse::<f64>()
                .ok()
        })
        .sum();
    (ticks as f64 - (span_s + bridges_s) * 200.0).abs() <= 20.0
}
