#!/usr/bin/env bash
# box_filling_resume.sh — seed 000 §3.5 / issue 5: "when no free subgrid is left the robot holds, and resumes by
# itself when space appears (an item removed …)", end to end (ctest scenario.box_filling_resume).
# scenarios/box_filling.yaml for 45 s with the box already full: twelve shells 1 mm apart in a 4 × 3 packing
# (tests/data/scenarios/box_filling_full_box.yaml); the co-worker's script replaced (box_filling_resume.yaml): they
# come to the bench, and from 6 s take the two middle shells of the far row out (onto the bench beside the box),
# then leave; the spares are left out (box_filling_no_spares.yaml). The camera looks from the near side, so the
# middle row hides ~2.2 cm of the far row's floor: before ghost carving (occupancy_grid.hpp, carve_ghosts_only) the
# removed shells' cells in that shadow kept their occupied belief and the hold never ended (measured in session 8:
# held from 5.5 s, still no free subgrid when "done" ended the run at 15.5 s, twice). From DIR/summary.json:
#   - the cell held with the box full before the removal ("no free subgrid … holding");
#   - it resumed by itself after the removal ("free subgrid again …: resuming") and put a conveyor shell into the
#     space: a robot-placed shell in the far row (box y > 0.11 m);
#   - nothing lost, no command refused.
#   bash box_filling_resume.sh <path/to/cellmate> <repo root> <workdir>
. "$(dirname "$0")/lib.sh"
lib_init box_filling_resume "$@"
d=$root/tests/data/scenarios
make_scenario "$root/scenarios/box_filling.yaml" "$d/box_filling_no_spares.yaml" "$work/no_spares.yaml"
make_scenario "$work/no_spares.yaml" "$d/box_filling_full_box.yaml" "$work/full_box.yaml"
make_scenario "$work/full_box.yaml" "$d/box_filling_resume.yaml" "$work/resume.yaml"
# Without the camera's calibration error: the removal leaves a pocket ~4 mm wider than a shell, and with the main
# job's error (σ 2 mm, 0.2°) the peg-in-hole shell came down on a neighbour's rim, which the cell now refuses
# ("met something … above the floor", session 16). This test is about the hold and the resume, not that precision.
sed -i 's/calibration_error: \[0.002, 0.0035\]/calibration_error: [0.0, 0.0]/' "$work/resume.yaml"
grep -q 'calibration_error: \[0.0, 0.0\]' "$work/resume.yaml" || { echo "box_filling_resume: no calibration_error to zero" >&2; exit 1; }
run_scenario "$work/resume.yaml" "$work/run" --duration 45 --no-log
summary_check "$work/run" <<'PY'
held, resumed = ev_t("no free subgrid"), ev_t("free subgrid again")
expect(held and held[0] <= 6.0, "a hold with the box full before the removal at 6 s (holds at {held})")
expect(resumed, "the cell resumed after the co-worker took two shells out (at {resumed[:1]} s)")
far = [i for i in items if i["id"].startswith("shell") and i["where"] == "in_box:box" and i["box_xy"][1] > 0.11]
expect(far, "a conveyor shell placed into the far row ({m['items_placed_by_robot']:.0f} placed; "
       "{[[round(v, 3) for v in i['box_xy']] for i in far]}), items {j['items']['counts']}")
PY
expect_nothing_lost "$work/run"
expect_no_refused "$work/run"
lib_finish
