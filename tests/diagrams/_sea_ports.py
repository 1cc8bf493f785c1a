"""The port check the electric and the hydraulic SEA builders share (tests/diagrams)."""

from simulation.simulator import vector_input_names, vector_output_names


def check_sea_ports(build, params, name, outputs, controller, load_mode, n_states):
    """Build ``build(params, controller=, load_mode=)`` and check its name and its exported
    ports against the documented ones: ``voltage`` (open loop) or ``force_reference`` first,
    ``load_velocity`` when the load motion is imposed, every output in ``outputs``' order, all
    of size 1; and its default context's (continuous, discrete) state sizes, ``n_states``.
    Returns the diagram and that context with every input fixed at 0."""
    d = build(params, controller=controller, load_mode=load_mode)
    assert d.get_name() == name
    first = "voltage" if controller == "open_loop" else "force_reference"
    expected_in = [first] + (["load_velocity"] if load_mode == "imposed" else [])
    assert vector_input_names(d) == expected_in
    assert vector_output_names(d) == outputs
    assert all(d.GetOutputPort(n).size() == 1 for n in outputs)
    assert all(d.GetInputPort(n).size() == 1 for n in expected_in)
    ctx = d.CreateDefaultContext()
    nc = ctx.num_continuous_states()
    assert (nc, ctx.num_total_states() - nc) == n_states
    for port in expected_in:
        d.GetInputPort(port).FixValue(ctx, [0.0])
    return d, ctx
