#!/usr/bin/env bash
# box_filling_layer.sh — seed 000 §3.5 / issue 5: "resumes by itself when space appears (… a new layer)", end to end
# (ctest scenario.box_filling_layer). scenarios/box_filling.yaml for 45 s with a box 12 cm tall (room for two layers
# of 5 cm shells) whose first layer is full (twelve shells 1 mm apart, tests/data/scenarios/box_filling_full_box.yaml),
# the spares replaced by a sheet (22 × 16 cm, 4 mm) on the bench, and the co-worker's script replaced
# (box_filling_layer.yaml): from 2 s they lay the sheet over the full layer, then leave. From DIR/summary.json:
#   - the cell held with the box full first ("no free subgrid … holding");
#   - it saw the new layer ("new layer … mm above the box floor"), resumed ("free subgrid again …") and put a conveyor
#     shell on it (a robot-placed shell in the box with its centre above the first layer's tops, z > 0.81 m);
#   - nothing lost, no command refused.
# Measured (session 9): held 5.46 s, new layer (54 mm, 100% of 30 samples flat) 10.43 s, resumed 10.49 s, the first
# shell on the layer at 29.52 s (z 0.834). A 24 × 18 cm sheet wedged in the co-worker's hand and turned the box 10°.
#   bash box_filling_layer.sh <path/to/cellmate> <repo root> <workdir>
. "$(dirname "$0")/lib.sh"
lib_init box_filling_layer "$@"
d=$root/tests/data/scenarios
make_scenario "$root/scenarios/box_filling.yaml" "$d/box_filling_no_spares.yaml" "$work/no_spares.yaml"
make_scenario "$work/no_spares.yaml" "$d/box_filling_full_box.yaml" "$work/full_box.yaml"
make_scenario "$work/full_box.yaml" "$d/box_filling_layer.yaml" "$work/layer.yaml"
run_scenario "$work/layer.yaml" "$work/run" --duration 45 --no-log
summary_check "$work/run" <<'PY'
held, resumed = ev_t("no free subgrid"), ev_t("free subgrid again")
layer = [(t, x) for t, x in ev if x.startswith("new layer")]
expect(held, "a hold with the first layer full (at {held[:1]} s)")
expect(layer and m["layers_started"] >= 1, "the sheet laid over the full layer taken as a new layer: {layer[:1]}")
expect(resumed, "the cell resumed on the new layer (at {resumed[:1]} s)")
up = [i for i in items if i["id"].startswith("shell") and i["where"] == "in_box:box" and i["position"][2] > 0.81]
expect(up, "a conveyor shell placed on the new layer ({m['items_placed_by_robot']:.0f} placed; "
       "{[[round(v, 3) for v in i['position']] for i in up]}), items {j['items']['counts']}")
PY
expect_nothing_lost "$work/run"
expect_no_refused "$work/run"
lib_finish
