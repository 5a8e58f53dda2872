//! The hard-case corpus (assets/hard/) against every technique and classification, on
//! lavapipe with validation: no NaN/Inf, agreement with the f64 reference, no validation
//! error, termination, determinism. Prints the matrix. The expensive cases (marked in their
//! files) run too.

mod common;
use common::with_gpu;
use std::path::Path;
use voltex::study::hard::{corpus, expected_cells, matrix, run_case, Status};

#[test]
fn every_hard_case_passes_everywhere_it_applies() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/hard");
    let cases = corpus(&dir).unwrap();
    assert!(cases.len() >= 15, "the corpus has {} cases", cases.len());
    let results = with_gpu(|ctx, sh| cases.iter().flat_map(|c| run_case(ctx, sh, c)).collect::<Vec<_>>());
    println!("{}", matrix(&results));
    let failures: Vec<String> = results
        .iter()
        .filter_map(|r| match &r.status {
            Status::Fail(m) => Some(format!("{} {:?} {:?}: {m}", r.case, r.technique, r.classification)),
            _ => None,
        })
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // Exactly the cells the corpus declares: every case x technique x classification, the
    // declared ones not applicable, all others passed.
    let (total, declared_na) = expected_cells(&cases);
    let passes = results.iter().filter(|r| matches!(r.status, Status::Pass)).count();
    let na = results.iter().filter(|r| matches!(r.status, Status::NotApplicable(_))).count();
    assert_eq!(results.len(), total, "cells run");
    assert_eq!(na, declared_na, "not-applicable cells");
    assert_eq!(passes, total - declared_na, "passed cells");
}
