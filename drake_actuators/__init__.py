"""drake-actuators: compliant-actuator components as scalar-generic Drake ``LeafSystem`` classes.

Importing the package installs one start-up fix for pydrake (below); the components live in
the sub-packages by physical domain (``electrical``, ``mechanical``, ``hydraulic``,
``pneumatic``, ``human``, ``sensors``, ``control``).
"""


def _fast_template_module_lookup():
    """pydrake's ``TemplateSystem`` finds the module of every template it defines and of every
    method template it instantiates with ``inspect.stack()`` (``cpp_template._get_module_from_stack``),
    which reads the source file of every frame on the stack: about 0.18 s per call, 86 calls when
    the paper modules are imported (15 of their 21 s under a profiler). The module of a frame is
    ``sys.modules[frame.f_globals["__name__"]]``; this replaces the lookup by that, with the
    same result, when pydrake has the function with that signature."""
    import inspect
    import sys

    try:
        from pydrake.common import cpp_template
    except ImportError:                      # pragma: no cover - pydrake is a dependency
        return
    original = getattr(cpp_template, "_get_module_from_stack", None)
    if original is None or getattr(original, "_drake_actuators_fast", False):
        return
    try:
        params = list(inspect.signature(original).parameters)
    except (TypeError, ValueError):          # pragma: no cover
        return
    if params != ["frame"]:                  # a pydrake whose helper changed: leave it alone
        return

    def _get_module_from_stack(frame=2):
        # inspect.stack()[frame] is the frame `frame` levels above this function
        f = sys._getframe(frame)
        module = sys.modules.get(f.f_globals.get("__name__"))
        return module if module is not None else original(frame + 1)

    _get_module_from_stack._drake_actuators_fast = True
    cpp_template._get_module_from_stack = _get_module_from_stack


_fast_template_module_lookup()
