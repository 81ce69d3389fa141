"""Sweep files (workflows/lib/sweep.py): configurations, grid and seeds as
written, and every mistake refused naming the file and the key."""

import sys
import tempfile
import textwrap
import unittest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "workflows" / "lib"))
import aggregate  # noqa: E402
import sweep  # noqa: E402

GOOD = """
sweep: 1
name: t
pipeline: pipelines/synthetic_slam.yaml
configurations:
  base: {}
  rgbd: {pipeline: pipelines/synthetic_slam_rgbd.yaml, set: {frames: 60}}
grid: {parallel: [false, true]}
set: {frames: 90}
seeds: 101-103
metrics:
  - {key: ate.ate_rmse_m, scale: 1000, label: ATE (mm)}
  - {key: task.outcome, equals: success}
  - {key: registered.failed_check, text: true}
  - {key: ate.ate_rmse_m, ratio_to: {parallel: false}}
  - {key: ate.ate_rmse_m, ratio_to: base+parallel=true}
"""


class SweepFileTest(unittest.TestCase):
    def write(self, text):
        f = tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False)
        f.write(textwrap.dedent(text))
        f.close()
        self.addCleanup(Path(f.name).unlink)
        return f.name

    def refused(self, text, *parts):
        path = self.write(text)
        with self.assertRaises(sweep.SweepError) as e:
            sweep.load(path, ROOT)
        message = str(e.exception)
        self.assertTrue(message.startswith(path + ":"), message)
        for p in parts:
            self.assertIn(p, message)

    def test_configurations_times_grid_with_the_common_arguments_overridden(self):
        s = sweep.load(self.write(GOOD), ROOT)
        self.assertEqual([c.name for c in s.configurations],
                         ["base+parallel=false", "base+parallel=true", "rgbd+parallel=false", "rgbd+parallel=true"])
        rgbd = s.configuration("rgbd+parallel=true")
        self.assertEqual(rgbd.pipeline, "pipelines/synthetic_slam_rgbd.yaml")
        self.assertEqual(dict(rgbd.set), {"frames": "60", "parallel": "true"})
        self.assertEqual(s.seeds, (101, 102, 103))
        self.assertEqual(len(s.cells()), 12)
        self.assertEqual(s.arguments(rgbd, 102)[-2:], ["--set", "seed=102"])
        self.assertIn("--set", s.arguments(rgbd, 102))
        self.assertIn("frames=60", s.arguments(rgbd, 102))

    def test_ratios_name_their_reference(self):
        s = sweep.load(self.write(GOOD), ROOT)
        by_grid, fixed = s.metrics[3], s.metrics[4]
        c = s.configuration("rgbd+parallel=true")
        self.assertEqual(s.reference(c, by_grid).name, "rgbd+parallel=false")
        self.assertEqual(s.reference(c, fixed).name, "base+parallel=true")
        self.assertIsNone(s.reference(c, s.metrics[0]))
        rows = [{"configuration": x, "seed": seed, "metrics": {"ate.ate_rmse_m": v}}
                for x, seed, v in [(s.configuration("rgbd+parallel=false"), 101, 0.002),
                                   (c, 101, 0.003)]]
        by_config = {x.name: [r for r in rows if r["configuration"].name == x.name] for x in s.configurations}
        table = "\n".join(aggregate._ratio_table(s, by_grid, by_config, [101]))
        self.assertIn("| rgbd+parallel=true | 1/1 | 1.50 |", table)
        self.assertIn("| rgbd+parallel=false | 1/1 | 1.00 |", table)
        self.assertIn("| base+parallel=true | 0/1 |", table)

    def test_metric_values(self):
        s = sweep.load(self.write(GOOD), ROOT)
        ate, outcome, check = s.metrics[:3]
        self.assertAlmostEqual(ate.value({"ate.ate_rmse_m": 0.0021}), 2.1)
        self.assertIsNone(ate.value({}))
        self.assertIsNone(ate.value({"ate.ate_rmse_m": "n/a"}))
        self.assertEqual(outcome.value({"task.outcome": "success"}), 1.0)
        self.assertEqual(outcome.value({"task.outcome": "incomplete"}), 0.0)
        self.assertEqual(check.value({"registered.failed_check": "fitness"}), "fitness")
        worst = aggregate.summarise([1.0, None, 3.0, 2.0], ate)
        self.assertEqual((worst["n"], worst["median"], worst["worst"]), (3, 2.0, 3.0))

    def test_mistakes_are_refused_naming_the_key(self):
        base = "sweep: 1\nname: t\npipeline: pipelines/synthetic_slam.yaml\nmetrics: [ate.ate_rmse_m]\n"
        self.refused("sweep: 2\nname: t\n", "sweep: format version 2")
        self.refused(base + "seeds: 9-3\n", "seeds: '9-3' is not a range")
        self.refused(base + "seeds: [1, 1]\n", "seeds: a seed is listed twice")
        self.refused(base + "sedes: [1]\n", "sedes: unknown key")
        self.refused(base.replace("synthetic_slam.yaml", "missing.yaml"), "pipeline: pipeline 'pipelines/missing.yaml'")
        self.refused(base + "configurations: {a: {set: {seed: 4}}}\n", "configurations.a", "the seed parameter")
        self.refused(base + "configurations: {a: {sett: {}}}\n", "configurations.a.sett: unknown key")
        self.refused(base + "set: {frames: {a: 1}}\n", "set.frames: value")
        self.refused(base + "grid: {frames: []}\n", "grid.frames: must be a non-empty list")
        self.refused(base + "accept_exit_codes: [0, 300]\n", "accept_exit_codes")
        self.refused(base.replace("metrics: [ate.ate_rmse_m]", "metrics: [{key: a, better: up}]"),
                     "metrics[0].better: 'up'")
        self.refused(base.replace("metrics: [ate.ate_rmse_m]", "metrics: []"), "metrics: name at least one")
        self.refused(base.replace("metrics: [ate.ate_rmse_m]", "metrics: [{key: a, ratio_to: nobody}]"),
                     "metrics[0].ratio_to: 'nobody' is not a configuration")
        self.refused(base.replace("metrics: [ate.ate_rmse_m]",
                                  "grid: {frames: [1, 2]}\nmetrics: [{key: a, ratio_to: {frames: 3}}]"),
                     "metrics[0].ratio_to.frames: 3 is not a value of grid.frames")
        self.refused(base + "table: ../outside.md\n", "table:")
        self.refused("sweep: 1\nname: [\n", "not YAML")
        with self.assertRaises(sweep.SweepError) as e:
            sweep.load("/nonexistent/sweep.yaml", ROOT)
        self.assertIn("/nonexistent/sweep.yaml: cannot read the sweep file", str(e.exception))


if __name__ == "__main__":
    unittest.main()
