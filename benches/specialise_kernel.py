#!/usr/bin/env python3
"""A prototype, not used by wingfarm (README "Kernel build"): rewrites a generated kernel so that
every call of the per-body and per-feather functions with literal arguments gets its own copy of
the function, those arguments turned into function-scope `const`s (a negative literal, the root's
parent -1, stays an argument: naga rejects a constant negative index even behind `if (p >= 0)`).
It shows which of naga's index clamps literal arguments would remove:

    cargo run --release --example kernel_spirv -- scenes/birds/eagle.toml /tmp/ks
    python3 benches/specialise_kernel.py /tmp/ks/kernel.wgsl /tmp/ks/specialised.wgsl
    cargo run --release --example kernel_spirv -- /tmp/ks/specialised.wgsl
"""
import re
import sys

FUNCTIONS = [
    "dynamics_pass1_body", "dynamics_pass2_body", "dynamics_pass3_body", "kinematics_body",
    "forces_body", "integrate_positions_body", "position_derivative_body", "set_prescribed_body",
    "normalize_quaternion_body", "feather_frames_group", "feather_aero_group_3", "blend_role",
    "set_overlap", "wing_targets",
]
LITERAL = re.compile(r"^([0-9][0-9.e+-]*[uif]?|true|false)$")


def function(src, name):
    """(parameters as (name, type), return clause, body) of `fn name`."""
    m = re.search(r"\nfn %s\(([^)]*)\)\s*(->\s*[^{]+)?\{" % name, src)
    if m is None:
        return None
    i, depth = m.end(), 1
    while depth:
        depth += {"{": 1, "}": -1}.get(src[i], 0)
        i += 1
    params = [p.split(":") for p in m.group(1).split(",") if p.strip()]
    return [(n.strip(), t.strip()) for n, t in params], m.group(2) or "", src[m.end():i - 1]


def main():
    src = open(sys.argv[1]).read()
    out, copies = src, []
    for name in FUNCTIONS:
        found = function(src, name)
        if found is None:
            continue
        params, ret, body = found
        count = 0

        def call(m):
            nonlocal count
            args = [a.strip() for a in m.group(1).split(",") if a.strip()]
            consts, kept_params, kept_args = [], [], []
            for (p, ty), a in zip(params, args):
                if LITERAL.match(a):
                    consts.append(f"    const {p}: {ty} = {a};\n")
                else:
                    kept_params.append(f"{p}: {ty}")
                    kept_args.append(a)
            copies.append(f"fn {name}__{count}({', '.join(kept_params)}) {ret}{{\n"
                          + "".join(consts) + body + "}\n")
            count += 1
            return f"{name}__{count - 1}({', '.join(kept_args)});"

        out = re.sub(r"(?<=\s)%s\(([^()]*)\);" % name, call, out)
        print(f"{name}: {count} calls specialised")
    open(sys.argv[2], "w").write(out + "\n// ---- specialised copies ----\n" + "".join(copies))


if __name__ == "__main__":
    main()
