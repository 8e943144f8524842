//! The `status` column's description names every status a row can carry (issue 29/34: it had
//! drifted to five of the six run statuses), so `aerotether schema` and the docs generated from
//! it cannot fall behind the enum again.

use aerotether::campaign::exec::{STATUS_INVALID, STATUS_PANIC};
use aerotether::run::Status;

#[test]
fn the_status_column_names_every_status() {
    let specs = aerotether::table::schema::summary_specs();
    let status = specs
        .iter()
        .find(|c| c.name == "status")
        .expect("a status column");
    let mut names: Vec<&str> = Status::ALL.iter().map(|s| s.as_str()).collect();
    names.extend([STATUS_INVALID, STATUS_PANIC]);
    for n in names {
        let named = status
            .description
            .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .any(|w| w == n);
        assert!(named, "status {n:?} missing from {:?}", status.description);
    }
}
