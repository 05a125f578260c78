//! Commands that need a rice-serving scene (`precheck`, `eval`) given the 2D one say so, with
//! exit 2, before any work (issue 12). Included by `tests/cli.rs`.

use crate::util::{assert_bad_input, psps, repo};

#[test]
fn precheck_and_eval_on_the_2d_scene_ask_for_rice_serving() {
    for args in [
        &["precheck", "--scene", "feeding-2d", "--delta", "0.1"][..],
        &["eval", "--scene", "feeding-2d"][..],
    ] {
        let out = psps(&repo(), args);
        assert_bad_input(&out, &["feeding-2d", "kind", "needs a rice-serving scene"]);
        assert!(!out.stderr.contains("unknown field"), "{}", out.stderr);
    }
}
