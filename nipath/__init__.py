"""nipath: non-intersecting, curvature-bounded paths for many robots.

The public surface::

    plan_json(request) -> response      JSON body in, verified GeoJSON body out
                                        (``should_stop=`` a termination condition)
    make_problem(request) -> Problem    validate a request body (obstacle maps)
    load_problem(request) -> Problem    the same for any map format (SVG, GeoJSON)
    plan(problem) -> Plan               the planner, a pure function
    verify(problem, response) -> Verdict  the independent checker
    advance(request, response, t)       the committed and parked robots at time t
    to_vda5050(request, response)       VDA 5050 orders, one per planned robot
    InputError, NipathError, Stopped    errors
    scenarios                           the thesis benchmark suite
"""

from nipath import scenarios
from nipath.api import plan_json, plan_to_geojson
from nipath.chaining import advance
from nipath.errors import InputError, NipathError, Stopped
from nipath.io import load_problem
from nipath.kernels import warm_up
from nipath.planner import Plan, Reason, RobotPlan, plan
from nipath.priority import SuccessClass
from nipath.problem import Options, Problem, Robot, Smoothing, make_problem
from nipath.render import render_svg
from nipath.vda5050 import to_vda5050
from nipath.verify import Verdict, Violation, verify

__version__ = "0.1.0"

__all__ = [
    "warm_up",
    "InputError",
    "NipathError",
    "Options",
    "Plan",
    "Problem",
    "Reason",
    "Robot",
    "RobotPlan",
    "Smoothing",
    "Stopped",
    "SuccessClass",
    "Verdict",
    "Violation",
    "__version__",
    "advance",
    "load_problem",
    "make_problem",
    "plan",
    "plan_json",
    "plan_to_geojson",
    "render_svg",
    "scenarios",
    "to_vda5050",
    "verify",
]
