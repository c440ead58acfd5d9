//! `Store::open_read_only` never writes, and −0 never makes a different sweep key.

use study::grid::{Axis, Grid};
use study::store::{Store, StoreError};
use study::sweep::SweepSpec;

#[test]
fn read_only_open_refuses_non_stores_and_leaves_them_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    for (name, bytes) in [("empty.sqlite", &b""[..]), ("text.txt", &b"hello\n"[..])] {
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        assert!(Store::open_read_only(&path).is_err(), "{name}");
        assert_eq!(std::fs::read(&path).unwrap(), bytes, "{name}");
    }
    let empty = dir.path().join("empty.sqlite");
    assert!(matches!(
        Store::open_read_only(&empty),
        Err(StoreError::NotAStore(_))
    ));
    assert!(Store::open_read_only(dir.path().join("missing.sqlite")).is_err());
    assert!(!dir.path().join("missing.sqlite").exists());
}

#[test]
fn read_only_store_reads_what_was_written() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("r.sqlite");
    let spec = SweepSpec::new(
        "x",
        Grid::new(vec!["alpha=0:1:1".parse::<Axis>().unwrap()]).unwrap(),
    );
    let def = spec.definition().unwrap();
    let id = Store::open(&path).unwrap().sweep_id(&def).unwrap();
    let before = std::fs::read(&path).unwrap();
    let ro = Store::open_read_only(&path).unwrap();
    assert_eq!(ro.find_sweep(&def).unwrap(), Some(id));
    assert_eq!(ro.sweeps().unwrap().len(), 1);
    // A write through it fails.
    assert!(ro
        .sweep_id(
            &SweepSpec::new("y", Grid::new(vec![]).unwrap())
                .definition()
                .unwrap()
        )
        .is_err());
    drop(ro);
    assert_eq!(std::fs::read(&path).unwrap(), before);
}

#[test]
fn negative_zero_gives_the_same_sweep_key() {
    let grid = Grid::new(vec!["alpha=0:1:1".parse::<Axis>().unwrap()]).unwrap();
    let mut a = SweepSpec::new("z", grid.clone());
    let mut b = SweepSpec::new("z", grid);
    a.params.damping = -0.0;
    b.params.damping = 0.0;
    let (ka, kb) = (
        a.definition().unwrap().canonical_json().unwrap(),
        b.definition().unwrap().canonical_json().unwrap(),
    );
    assert_eq!(ka, kb);
    assert!(!ka.contains("-0.0"), "{ka}");
}
