"""``nipath.warm_up`` compiles every kernel a plan uses, so that no request pays for it.

Run in a fresh interpreter: in the test process other tests have compiled them already.
"""

import json
import subprocess
import sys
import textwrap

PROBE = textwrap.dedent(
    """
    import json
    from numba.core.registry import CPUDispatcher

    import nipath
    from nipath import kernels, scenarios
    from nipath.geometry import grid

    def signatures():
        return {
            f"{m.__name__}.{name}": len(v.signatures)
            for m in (kernels, grid)
            for name, v in vars(m).items()
            if isinstance(v, CPUDispatcher)
        }

    nipath.warm_up()
    before = signatures()
    for extra in ({}, {"strategy": "thesis"}, {"waves": True}):
        nipath.plan_json(dict(scenarios.aisles(20, 12, seed=1).request, **extra))
        nipath.plan_json(dict(scenarios.random_pairs(12, 6, seed=2).request, **extra))
    after = signatures()
    print(json.dumps(sorted(k for k in after if after[k] > before.get(k, 0))))
    """
)


def test_no_kernel_compiles_after_warm_up():
    out = subprocess.run(
        [sys.executable, "-c", PROBE], capture_output=True, text=True, check=True, timeout=600
    )
    compiled_late = json.loads(out.stdout.strip().splitlines()[-1])
    assert compiled_late == [], f"compiled in a request, not by nipath.warm_up: {compiled_late}"
