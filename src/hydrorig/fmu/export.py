"""Write an FMI 2.0 co-simulation FMU: modelDescription.xml, the C sources, a binary.

:func:`export_fmu` builds the scenario's circuit, generates its model (:mod:`.generate`),
prints it as C (:mod:`hydrorig.circuit.cprint`), adds the FMI interface (``c/hr_fmi2.c``) and
a generated header with the variables' table, compiles a shared library for this platform with
the system C compiler and zips it all.  The sources travel in ``sources/`` (listed in
``modelDescription.xml``) so that an importer on another platform can build its own binary.
"""

from __future__ import annotations

import hashlib
import math
import os
import platform
import subprocess
import sys
import tempfile
import zipfile
from collections.abc import Mapping
from datetime import UTC, datetime
from importlib import resources
from importlib.metadata import version
from pathlib import Path
from typing import Any, cast
from xml.sax.saxutils import escape, quoteattr

from ..circuit import cprint
from ..engine.core import P_LIMIT
from ..params import load as load_params
from ..params.schema import SPECS
from ..scenarios import load_scenario
from ..units import _UREG, from_si
from .generate import ARRAYS, ExportError, Model, Var, c_code, make_model

ROLE_CODES = {
    "key": 0,
    "packed": 1,
    "packed-derived": 2,
    "packed-input": 2,
    "ctrl": 2,
    "input": 3,
    "output": 4,
    "int-param": 0,
    "int-calc": 2,
}
ARRAY_CODES = {a: i for i, a in enumerate(ARRAYS)}
SOURCES = ("hr_model.c", "hr_fmi2.c")
HEADERS = ("hr_model.h", "hr_fmi2.h")
CFLAGS = ("-O2", "-std=c99", "-ffp-contract=off", "-fPIC", "-shared", "-fvisibility=hidden")


def platform_folder() -> str:
    """The FMI 2.0 binaries folder of this machine (linux64, darwin64, win64)."""
    bits = "64" if sys.maxsize > 2**32 else "32"
    system = platform.system().lower()
    return {"linux": "linux", "darwin": "darwin", "windows": "win"}.get(system, system) + bits


def shared_suffix() -> str:
    return {"darwin": ".dylib", "windows": ".dll"}.get(platform.system().lower(), ".so")


def export_fmu(
    scenario: Any = "standard-step",
    out: str | Path = "hydrorig.fmu",
    *,
    circuit: str | None = None,
    params: str | None = None,
    overrides: Mapping[str, Any] | None = None,
    controllers: str = "thesis",
    compile: bool = True,
    model_identifier: str | None = None,
) -> Path:
    """Write the FMU of ``scenario`` (a name, a TOML path or a Scenario) to ``out``.

    ``circuit`` replaces the scenario's circuit, ``params`` its parameter set, ``overrides``
    are dotted-key values (units allowed); ``controllers``: ``"thesis"`` (the 1 kHz
    controllers inside, the speed command in) or ``"none"`` (the actuators in).  ``compile``:
    build the binary for this platform (else a source-only FMU)."""
    ov = dict(overrides or {})
    if circuit is not None:
        ov["scenario.circuit"] = circuit
    if isinstance(scenario, str):
        sc = load_scenario(scenario, ov or None, params=params)
    else:
        sc = scenario
        if params is not None:
            sc = sc.with_(params=load_params(params))
        if ov:
            sc = sc.set(ov)
    model = make_model(sc, controllers)
    ident = model_identifier or f"hydrorig_{model.circuit.name}_{controllers}".replace("-", "_")
    if not ident.isidentifier():
        raise ExportError(f"model identifier {ident!r} is not a C identifier")
    files = sources(model, ident)
    out = Path(out)
    with tempfile.TemporaryDirectory(prefix="hr_fmu_") as tmp:
        root = Path(tmp)
        (root / "sources").mkdir()
        for name, text in files.items():
            (root / "sources" / name).write_text(text)
        guid = _guid(files)
        (root / "sources" / "hr_model.h").write_text(files["hr_model.h"].replace("@GUID@", guid))
        (root / "modelDescription.xml").write_text(model_description(model, ident, guid))
        (root / "documentation").mkdir()
        (root / "documentation" / "index.html").write_text(documentation(model, ident))
        if compile:
            bdir = root / "binaries" / platform_folder()
            bdir.mkdir(parents=True)
            build_binary(root / "sources", bdir / f"{ident}{shared_suffix()}")
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp_out = out.with_name(out.name + f".{os.getpid()}.tmp")
        with zipfile.ZipFile(tmp_out, "w", zipfile.ZIP_DEFLATED) as zf:
            for path in sorted(root.rglob("*")):
                if path.is_file():
                    zf.write(path, path.relative_to(root).as_posix())
        os.replace(tmp_out, out)
    return out


def find_compiler() -> str:
    try:
        return cprint._find_compiler()
    except cprint.CCompilerError as exc:
        raise ExportError(str(exc)) from None


def build_binary(src_dir: Path, target: Path) -> Path:
    """Compile the FMU's sources into a shared library (``cc -O2 -std=c99 -ffp-contract=off``)."""
    cc = find_compiler()
    cmd = [cc, *CFLAGS, "-o", str(target), *(str(src_dir / s) for s in SOURCES), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise ExportError(f"{' '.join(cmd)} failed:\n{proc.stderr.strip()}")
    return target


def _guid(files: Mapping[str, str]) -> str:
    h = hashlib.sha1()
    for name in sorted(files):
        h.update(name.encode())
        h.update(files[name].encode())
    d = h.hexdigest()
    return "{" + f"{d[:8]}-{d[8:12]}-{d[12:16]}-{d[16:20]}-{d[20:32]}" + "}"


# --------------------------------------------------------------------------- C sources


def _c_string(s: str) -> str:
    out = []
    for ch in s:
        if ch in '\\"':
            out.append("\\" + ch)
        elif ch == "\n":
            out.append("\\n")
        elif 32 <= ord(ch) < 127:
            out.append(ch)
        else:
            out.append("?")
    return '"' + "".join(out) + '"'


def _c_double(v: float) -> str:
    if math.isnan(v):
        return "NAN"
    if math.isinf(v):
        return "INFINITY" if v > 0 else "(-INFINITY)"
    return repr(float(v))


def sources(model: Model, ident: str) -> dict[str, str]:
    """The FMU's C sources: the generated model, its header, the FMI interface."""
    src, funcs = c_code(model)
    c = model.circuit
    sizes = model.sizes
    reals = [v for v in model.variables if v.type == "Real"]
    ints = [v for v in model.variables if v.type == "Integer"]
    H: list[str] = [
        f"/* Generated by hydrorig.fmu.export for {ident}: the variables, tables and entry points of the "
        "model.  Do not edit. */",
        "#ifndef HR_MODEL_H",
        "#define HR_MODEL_H",
        "",
        "#include <math.h>",
        "",
        f"#define HR_MODEL_IDENTIFIER {_c_string(ident)}",
        '#define HR_GUID "@GUID@"',
        f"#define HR_DT_C {_c_double(1.0 / float(model.scenario.control_rate))}",
        f'#define HR_P_LIMIT_TEXT "{_p_limit_text()}"',
    ]
    for a in ARRAYS:
        H.append(f"#define HR_N_{a.upper()} {max(sizes[a], 1)}")
        H.append(f"#define HR_A_{a.upper()} {ARRAY_CODES[a]}")
    H += [
        f"#define HR_NRV {len(reals)}",
        f"#define HR_NIV {len(ints)}",
        f"#define HR_CS_T {model.cs_names.index('t')}",
        f"#define HR_N_ERRORS {len(model.errors)}",
        f"#define HR_N_DERIV_INPUTS {len(model.derivation_inputs)}",
        "#define HR_R_PARAM 0",
        "#define HR_R_PACKED 1",
        "#define HR_R_CALC 2",
        "#define HR_R_INPUT 3",
        "#define HR_R_OUTPUT 4",
        "",
        "typedef struct { const char *name; int array; int index; int role; double start; double lo; double hi; "
        "int lo_open; const char *unit; } hr_var;",
        "",
    ]

    def row(v: Var) -> str:
        return (
            f"    {{{_c_string(v.name)}, {ARRAY_CODES[v.array]}, {v.index}, {ROLE_CODES[v.role]}, "
            f"{_c_double(v.start if not math.isnan(v.start) else 0.0)}, {_c_double(v.lo)}, {_c_double(v.hi)}, "
            f"{int(v.lo_open)}, {_c_string(v.unit)}}},"
        )

    H.append("static const hr_var HR_REAL[HR_NRV] = {")
    H += [row(v) for v in reals]
    H.append("};")
    H.append(f"static const hr_var HR_INT[{max(len(ints), 1)}] = {{")
    H += [row(v) for v in ints] or ['    {"", 0, 0, 0, 0.0, 0.0, 0.0, 0, ""},']
    H.append("};")
    H.append(
        "static const char *const HR_STATE_NAMES[HR_N_X] = {" + ", ".join(_c_string(s) for s in c.state_names) + "};"
    )
    H.append("static const char *const HR_P_NAMES[HR_N_P] = {" + ", ".join(_c_string(s) for s in c.param_names) + "};")
    errs = model.errors or ["(none)"]
    H.append(f"static const char *const HR_ERRORS[{len(errs)}] = {{")
    H += [f"    {_c_string(e)}," for e in errs]
    H.append("};")
    di = list(model.derivation_inputs) or [0]
    H.append(f"static const int HR_DERIV_INPUTS[{len(di)}] = {{{', '.join(map(str, di))}}};")
    for name, arr in model.tables.items():
        vals = ", ".join(_c_double(float(x)) for x in arr)
        H.append(f"static const double HR_TAB_{name}[{max(len(arr), 1)}] = {{{vals}}};")
    H.append("")
    for f in funcs:
        H.append(f.prototype + ";")
    H.append("")
    # one call per entry, its arguments from the printed prototype
    for f in funcs:
        args = []
        for prm in f.params:
            if prm.name in model.tables:
                args.append(f"HR_TAB_{prm.name}")
                if prm.len_name:
                    args.append(f"{len(model.tables[prm.name])}LL")
            elif prm.name in ARRAYS:
                args.append(f"(I)->{prm.name}")
                if prm.len_name:
                    args.append(f"HR_N_{prm.name.upper()}")
            else:
                raise ExportError(f"entry {f.c_name}: unexpected parameter {prm.name}")
        H.append(f"#define HR_CALL_{f.py_func.__name__}(I) {f.c_name}({', '.join(args)})")
    H += ["", "#endif", ""]
    model_c = (
        "/* Generated by hydrorig.fmu from the circuit's declarations (hydrorig.circuit.cprint).  Do not edit.\n"
        "   Compile without -ffast-math and with -ffp-contract=off: it then reproduces the engine bit for bit. */\n"
        '#if defined(__GNUC__) && !defined(__clang__)\n#pragma GCC optimize("fp-contract=off")\n#endif\n'
        "#if defined(__clang__)\n#pragma clang fp contract(off)\n#endif\n"
        '#include "hr_model.h"\n' + src
    )
    cdir = resources.files("hydrorig.fmu") / "c"
    return {
        "hr_model.c": model_c,
        "hr_model.h": "\n".join(H),
        "hr_fmi2.c": (cdir / "hr_fmi2.c").read_text(),
        "hr_fmi2.h": (cdir / "hr_fmi2.h").read_text(),
    }


def _p_limit_text() -> str:
    return f"{P_LIMIT / 1e6:g} MPa"


# --------------------------------------------------------------------------- modelDescription.xml

_DISPLAY = {
    "Pa": (("MPa", 1e-6), ("bar", 1e-5)),
    "rad": (("deg", 180.0 / math.pi),),
    "rad/s": (("rpm", 30.0 / math.pi),),
    "m^3/s": (("l/min", 6e4),),
    "s": (("ms", 1e3),),
    "m^3": (("cm^3", 1e6),),
    "m^2": (("mm^2", 1e6),),
    "m": (("mm", 1e3),),
}
_BASE = {
    "[mass]": "kg",
    "[length]": "m",
    "[time]": "s",
    "[current]": "A",
    "[temperature]": "K",
    "[substance]": "mol",
    "[luminosity]": "cd",
}


def _base_unit(unit: str) -> str:
    """The <BaseUnit> element of an SI unit string ('' where its exponents are not integers)."""
    if not unit:
        return ""
    try:
        u = _UREG.Unit(unit)
        q = _UREG.Quantity(1.0, u).to_base_units()
        # pint types exponents as any number; a unit's are real
        dims = cast("dict[str, float]", dict(q.dimensionality))
        rad = sum(cast(float, exp) for name, exp in u._units.items() if name in ("radian", "degree"))
        factor = float(q.magnitude)
    except Exception:
        return ""
    attrs = []
    for dim, exp in dims.items():
        if dim not in _BASE or abs(exp - round(exp)) > 1e-12:
            return ""
        if round(exp):
            attrs.append(f'{_BASE[dim]}="{int(round(exp))}"')
    if abs(rad - round(rad)) > 1e-12:
        return ""
    if round(rad):
        attrs.append(f'rad="{int(round(rad))}"')
    if abs(factor - 1.0) > 1e-15:
        attrs.append(f'factor="{factor!r}"')
    return f"<BaseUnit {' '.join(attrs)}/>" if attrs else "<BaseUnit/>"


def _display_units(model: Model) -> dict[str, dict[str, float]]:
    out: dict[str, dict[str, float]] = {}
    for v in model.variables:
        if v.unit:
            out.setdefault(v.unit, {})
            for name, factor in _DISPLAY.get(v.unit, ()):
                out[v.unit][name] = factor
    for v in model.variables:
        s = SPECS.get(v.name)
        if s is not None and s.edge_unit and v.unit and s.edge_unit != v.unit:
            try:
                out[v.unit][s.edge_unit] = float(from_si(1.0, s.edge_unit, s.unit))
            except Exception:
                pass
    return out


def _display_of(v: Var) -> str | None:
    s = SPECS.get(v.name)
    if s is not None and s.edge_unit and s.edge_unit != v.unit:
        return s.edge_unit
    if v.unit == "rad" and v.role in ("output", "key", "packed"):
        return "deg"
    return None


def _num(v: float) -> str:
    return repr(float(v))


def model_description(model: Model, ident: str, guid: str) -> str:
    """modelDescription.xml (FMI 2.0, co-simulation)."""
    sc, c = model.scenario, model.circuit
    units = _display_units(model)
    desc = (
        f"hydrorig: circuit {c.name!r} with parameter set {sc.params.name!r} (scenario {sc.name!r}), "
        + (
            "the 1 kHz controllers inside (input: the motor speed command)"
            if model.controllers == "thesis"
            else "no controllers (inputs: the actuators)"
        )
        + f"; plant: RK4, solver.n_sub steps per {1e3 / sc.control_rate:g} ms control period. Fixed at export: "
        + ", ".join(f"{k} = {v}" for k, v in sorted(model.structural.items()))
        + (". " + "; ".join(model.notes) if model.notes else "")
        + "."
    )
    L = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<fmiModelDescription fmiVersion="2.0" modelName={quoteattr(ident)} guid="{guid}"',
        f"  description={quoteattr(desc)}",
        f'  generationTool="hydrorig {_version()}" generationDateAndTime="{_now()}"',
        '  variableNamingConvention="structured" numberOfEventIndicators="0">',
        f'  <CoSimulation modelIdentifier="{ident}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true"',
        '    canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false"',
        '    canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="false"',
        '    canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false">',
        "    <SourceFiles>",
    ]
    L += [f'      <File name="{s}"/>' for s in SOURCES]
    L += ["    </SourceFiles>", "  </CoSimulation>", "  <UnitDefinitions>"]
    for u in sorted(units):
        base = _base_unit(u)
        inner = ([f"      {base}"] if base else []) + [
            f'      <DisplayUnit name={quoteattr(n)} factor="{_num(f)}"/>' for n, f in sorted(units[u].items())
        ]
        if inner:
            L += [f"    <Unit name={quoteattr(u)}>"] + inner + ["    </Unit>"]
        else:
            L.append(f"    <Unit name={quoteattr(u)}/>")
    L += [
        "  </UnitDefinitions>",
        "  <LogCategories>",
        '    <Category name="logStatusError" description="errors: a value out of range, a run stopped"/>',
        '    <Category name="logStatusWarning" description="warnings"/>',
        "  </LogCategories>",
        f'  <DefaultExperiment startTime="0.0" stopTime="{_num(sc.duration)}" stepSize="{_num(1.0 / sc.control_rate)}"/>',
        "  <VendorAnnotations>",
        '    <Tool name="hydrorig">',
        f"      <Export scenario={quoteattr(sc.name)} parameterSet={quoteattr(sc.params.name)} "
        f"circuit={quoteattr(c.name)} controllers={quoteattr(model.controllers)}>",
    ]
    for v in model.variables:
        if v.source:
            L.append(f"        <Source variable={quoteattr(v.name)} text={quoteattr(v.source)}/>")
    L += ["      </Export>", "    </Tool>", "  </VendorAnnotations>", "  <ModelVariables>"]
    index: dict[str, int] = {}
    for i, v in enumerate(model.variables, 1):
        index[v.name] = i
        d = v.description + (f" [source: {v.source}]" if v.source else "")
        attrs = [
            f"name={quoteattr(v.name)}",
            f'valueReference="{v.vr}"',
            f"description={quoteattr(d)}",
            f'causality="{v.causality}"',
            f'variability="{v.variability}"',
        ]
        if v.initial and v.causality not in ("input",):
            attrs.append(f'initial="{v.initial}"')
        t = [f"<{v.type}"]
        if v.type == "Real" and v.unit:
            t.append(f"unit={quoteattr(v.unit)}")
            du = _display_of(v)
            if du and du in units.get(v.unit, {}):
                t.append(f"displayUnit={quoteattr(du)}")
        if v.causality in ("parameter", "input") or v.initial in ("exact", "approx"):
            t.append(f'start="{_num(v.start) if v.type == "Real" else int(v.start)}"')
        if v.causality == "parameter":
            if math.isfinite(v.lo):
                t.append(f'min="{_num(v.lo) if v.type == "Real" else int(v.lo)}"')
            if math.isfinite(v.hi):
                t.append(f'max="{_num(v.hi) if v.type == "Real" else int(v.hi)}"')
        L.append(f"    <ScalarVariable {' '.join(attrs)}>")
        L.append(f"      {' '.join(t)}/>")
        L.append("    </ScalarVariable>")
    L += ["  </ModelVariables>", "  <ModelStructure>", "    <Outputs>"]
    outs = [index[v.name] for v in model.variables if v.causality == "output"]
    L += [f'      <Unknown index="{i}"/>' for i in outs]
    L += ["    </Outputs>", "    <InitialUnknowns>"]
    init = sorted(
        index[v.name]
        for v in model.variables
        if v.causality == "calculatedParameter" or (v.causality == "output" and v.initial != "exact")
    )
    L += [f'      <Unknown index="{i}"/>' for i in init]
    L += ["    </InitialUnknowns>", "  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(L)


def _version() -> str:
    try:
        return version("hydrorig")
    except Exception:
        return "0"


def _now() -> str:
    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def documentation(model: Model, ident: str) -> str:
    """documentation/index.html: what the FMU is, its inputs, outputs and parameters."""
    sc = model.scenario
    rows = []
    for v in model.variables:
        rows.append(
            "<tr>"
            + "".join(
                f"<td>{escape(str(x))}</td>"
                for x in (
                    v.name,
                    v.causality,
                    v.variability,
                    v.unit,
                    "" if v.causality in ("output", "local", "calculatedParameter") else f"{v.start:.9g}",
                    v.description,
                    v.source,
                )
            )
            + "</tr>"
        )
    return (
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>" + escape(ident) + "</title></head><body>"
        f"<h1>{escape(ident)}</h1><p>Exported by hydrorig from scenario {escape(sc.name)} with parameter set "
        f"{escape(sc.params.name)}, controllers: {escape(model.controllers)}. See hydrorig's docs/fmu.md.</p>"
        "<p>Fixed at export: "
        + escape(", ".join(f"{k} = {v}" for k, v in sorted(model.structural.items())))
        + "</p>"
        + "".join(f"<p>{escape(n)}</p>" for n in model.notes)
        + "<table border='1'><tr><th>name</th><th>causality</th><th>variability</th><th>unit</th><th>start</th>"
        "<th>description</th><th>source</th></tr>" + "".join(rows) + "</table></body></html>\n"
    )
