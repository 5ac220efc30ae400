//! Locating the example-robot-data URDFs for the benches (shared by bench targets).

use std::path::PathBuf;

/// The example-robot-data `robots/` folder: `$KINORETIME_ROBOTS` if set, else asked of the
/// Python that has `pip install example-robot-data`.
pub fn robots_dir() -> Option<PathBuf> {
    if let Ok(dir) = std::env::var("KINORETIME_ROBOTS") {
        return Some(PathBuf::from(dir));
    }
    let out = std::process::Command::new("python3")
        .args([
            "-c",
            "import sys,pathlib\nfor p in map(pathlib.Path, sys.path):\n    d = p / \
                'cmeel.prefix/share/example-robot-data/robots'\n    if d.is_dir(): print(d); \
                break",
        ])
        .output()
        .ok()?;
    let dir = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (!dir.is_empty()).then(|| PathBuf::from(dir))
}

/// TALOS (free-flyer) and Panda, the two reference models of the benches.
#[allow(dead_code)] // not every bench target uses it
pub fn bench_models() -> Vec<(&'static str, rbd::Model)> {
    let Some(dir) = robots_dir() else {
        eprintln!(
            "example-robot-data not found: pip install example-robot-data, or set \
            KINORETIME_ROBOTS"
        );
        return Vec::new();
    };
    let load = |rel: &str, floating_base: bool| {
        let options = rbd::UrdfOptions {
            floating_base,
            ..Default::default()
        };
        rbd::model_from_urdf_file(dir.join(rel), options).expect("example-robot-data URDF loads")
    };
    vec![
        ("talos", load("talos_data/robots/talos_reduced.urdf", true)),
        ("panda", load("panda_description/urdf/panda.urdf", false)),
    ]
}
