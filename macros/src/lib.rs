//! `robot!("dir")`: flexjoint's generated dynamics inside your own crate.
