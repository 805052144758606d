#!/usr/bin/env python3
"""Pellet conformance: DRKL's native closure must equal what Pellet entails.

Input: a directory laid out by `cargo run -p drkl-swrl --example conformance_cases` (or by the
runtime's `drkl facts` / `drkl closure`):

    DIR/drkg.owl, DIR/drkg.nt        the compiled ontology + SWRL rules
    DIR/heads.json                    {predicate or class IRI: [rule ids concluding it]}
    DIR/cases/<name>/facts.nt         the scene's initial facts (N-Triples)
    DIR/cases/<name>/closure.jsonl    the native closure, one assertion per line:
                                      {"kind": "class"|"object"|"data", "predicate": IRI,
                                       "subject": IRI, "object": IRI or number}
    DIR/cases/<name>/case.json        {"scene": id, "namespace": IRI, "native_us": float, ...}

For each case it loads drkg.owl + facts.nt into a fresh owlready2 world, runs Pellet with
property and data-property inference, reads every assertion about the scene's named
individuals back with SPARQL, and compares the two sets. It first runs Pellet's CLI once over
drkg.nt and fails on any "Ignoring rule" (Pellet silently skips rules it cannot evaluate).

Pellet's realisation lists each individual under its most specific classes and owlready2
skips property values whose inverse is already stored, so Pellet's side is closed under the
ontology's class and property hierarchy, inverses, symmetry and transitivity (all entailed)
before comparing; the native closure is already closed under those axioms.

Prints one line per case and a closing "conformance: N passed, N failed"; exits 1 on any
mismatch, inconsistency or ignored rule. See shared/design/PELLET.md for the facts behind the
owlready2 settings used here.
"""

import argparse
import datetime
import glob
import json
import os
import platform
import subprocess
import sys
import time

XSD_DOUBLE = "http://www.w3.org/2001/XMLSchema#double"
OWL = "http://www.w3.org/2002/07/owl#"
IGNORED_TYPES = {OWL + "Thing", OWL + "NamedIndividual"}
RDF_TYPE = "http://www.w3.org/1999/02/22-rdf-syntax-ns#type"


def import_owlready():
    try:
        import owlready2
    except ImportError:
        sys.exit("pellet_check: owlready2 is missing; run tools/conformance/setup.sh and use .venv/bin/python")
    if owlready2.VERSION != "0.49":
        print(f"pellet_check: warning: owlready2 {owlready2.VERSION}; 0.49 is the version known to run Pellet on OpenJDK 17",
              file=sys.stderr)
    owlready2.set_datatype_iri(float, XSD_DOUBLE)
    owlready2.reasoning.JAVA_MEMORY = int(os.environ.get("JAVA_MEMORY", "8000"))
    return owlready2


def pellet_classpath(owlready2):
    jars = sorted(glob.glob(os.path.join(os.path.dirname(owlready2.__file__), "pellet", "*.jar")))
    return os.pathsep.join(jars)


def check_no_ignored_rules(owlready2, nt_path):
    """Pellet's CLI warns "Ignoring rule" for every rule it will not apply."""
    command = [owlready2.JAVA_EXE, "-Xmx%sM" % owlready2.reasoning.JAVA_MEMORY, "-cp", pellet_classpath(owlready2),
               "pellet.Pellet", "realize", "-v", "--loader", "Jena", "--input-format", "N-Triples",
               "--ignore-imports", nt_path]
    proc = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, check=False)
    out = proc.stdout.decode("utf-8", "replace")
    ignored = [line for line in out.splitlines() if "Ignoring rule" in line]
    if proc.returncode != 0:
        return [f"pellet realize exited {proc.returncode}: {out[-2000:]}"]
    return ignored


def iri_of(x):
    iri = getattr(x, "iri", None)
    if iri is not None:
        return iri
    return x if isinstance(x, str) else None


def run_pellet(owlready2, ontology_path, facts_path):
    world = owlready2.World()
    world.get_ontology("file://" + os.path.abspath(ontology_path)).load()
    with open(facts_path, "rb") as f:
        world.get_ontology("https://w3id.org/drkl/scene/facts").load(fileobj=f, format="ntriples")
    t0 = time.perf_counter()
    owlready2.sync_reasoner_pellet(world, infer_property_values=True, infer_data_property_values=True, debug=0)
    return world, time.perf_counter() - t0


def sparql_pairs(world, query):
    out = []
    for row in world.sparql(query):
        out.append(row)
    return out


class Schema:
    """The class and property axioms Pellet's side is closed under."""

    def __init__(self, world):
        self.sup_class = {}
        for a, b in sparql_pairs(world, "SELECT ?a ?b WHERE { ?a rdfs:subClassOf ?b . }"):
            a, b = iri_of(a), iri_of(b)
            if a and b:
                self.sup_class.setdefault(a, set()).add(b)
        for a, b in sparql_pairs(world, "SELECT ?a ?b WHERE { ?a owl:equivalentClass ?b . }"):
            a, b = iri_of(a), iri_of(b)
            if a and b:
                self.sup_class.setdefault(a, set()).add(b)
                self.sup_class.setdefault(b, set()).add(a)
        self.sup_prop = {}
        for a, b in sparql_pairs(world, "SELECT ?a ?b WHERE { ?a rdfs:subPropertyOf ?b . }"):
            a, b = iri_of(a), iri_of(b)
            if a and b:
                self.sup_prop.setdefault(a, set()).add(b)
        self.inverse = {}
        for a, b in sparql_pairs(world, "SELECT ?a ?b WHERE { ?a owl:inverseOf ?b . }"):
            a, b = iri_of(a), iri_of(b)
            if a and b:
                self.inverse.setdefault(a, set()).add(b)
                self.inverse.setdefault(b, set()).add(a)
        self.symmetric = {iri_of(r[0]) for r in sparql_pairs(world, "SELECT ?p WHERE { ?p a owl:SymmetricProperty . }")}
        self.transitive = {iri_of(r[0]) for r in sparql_pairs(world, "SELECT ?p WHERE { ?p a owl:TransitiveProperty . }")}

    def superclasses(self, c):
        seen, todo = {c}, [c]
        while todo:
            for s in self.sup_class.get(todo.pop(), ()):
                if s not in seen:
                    seen.add(s)
                    todo.append(s)
        return seen

    def superproperties(self, p):
        seen, todo = {p}, [p]
        while todo:
            for s in self.sup_prop.get(todo.pop(), ()):
                if s not in seen:
                    seen.add(s)
                    todo.append(s)
        return seen

    def close_objects(self, triples):
        triples = set(triples)
        while True:
            new = set()
            for (s, p, o) in triples:
                for q in self.superproperties(p):
                    new.add((s, q, o))
                for q in self.inverse.get(p, ()):
                    new.add((o, q, s))
                if p in self.symmetric:
                    new.add((o, p, s))
            by_prop = {}
            for (s, p, o) in triples:
                if p in self.transitive:
                    by_prop.setdefault(p, []).append((s, o))
            for p, pairs in by_prop.items():
                succ = {}
                for s, o in pairs:
                    succ.setdefault(s, set()).add(o)
                for s, o in pairs:
                    for o2 in succ.get(o, ()):
                        new.add((s, p, o2))
            if new <= triples:
                return triples
            triples |= new


def pellet_assertions(world, in_scene):
    schema = Schema(world)
    out = set()
    for s, c in sparql_pairs(world, "SELECT ?s ?c WHERE { ?s a ?c . }"):
        s, c = iri_of(s), iri_of(c)
        if s and c and in_scene(s):
            for sup in schema.superclasses(c):
                if sup not in IGNORED_TYPES:
                    out.add(("class", RDF_TYPE, s, sup))
    objects = set()
    for s, p, o in sparql_pairs(world, "SELECT ?s ?p ?o WHERE { ?s ?p ?o . ?p a owl:ObjectProperty . }"):
        s, p, o = iri_of(s), iri_of(p), iri_of(o)
        if s and p and o:
            objects.add((s, p, o))
    for s, p, o in schema.close_objects(objects):
        if in_scene(s):
            out.add(("object", p, s, o))
    for s, p, o in sparql_pairs(world, "SELECT ?s ?p ?o WHERE { ?s ?p ?o . ?p a owl:DatatypeProperty . }"):
        s, p = iri_of(s), iri_of(p)
        if s and p and in_scene(s) and isinstance(o, (int, float)) and not isinstance(o, bool):
            for q in schema.superproperties(p):
                out.add(("data", q, s, float(o)))
    return out


def native_assertions(path, in_scene):
    out = set()
    with open(path, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line:
                continue
            a = json.loads(line)
            obj = a["object"]
            if a["kind"] == "data":
                obj = float(obj)
            if in_scene(a["subject"]):
                out.add((a["kind"], a["predicate"], a["subject"], obj))
    return out


def rules_for(assertion, heads):
    kind, pred, _s, obj = assertion
    key = obj if kind == "class" else pred
    return heads.get(key, [])


def assertion_key(a):
    """The JSON line drkl writes for an assertion (keys of derivations.json)."""
    kind, pred, s, o = a
    return json.dumps({"kind": kind, "predicate": pred, "subject": s, "object": o}, separators=(",", ":"))


def explain(a, heads, derivations, native_side):
    """Which rules are involved: the native derivations of a native-only assertion, or the rules
    whose head concludes the predicate of a Pellet-only one."""
    if native_side:
        rules = derivations.get(assertion_key(a))
        if rules:
            return "derived natively by " + ", ".join(rules)
    rules = rules_for(a, heads)
    if not rules:
        return "no rule concludes it (an ontology axiom does)"
    more = f" and {len(rules) - 8} more" if len(rules) > 8 else ""
    return "rules concluding it: " + ", ".join(rules[:8]) + more


def show(a):
    kind, pred, s, o = a
    short = lambda iri: iri.split("#")[-1] if isinstance(iri, str) else repr(iri)
    if kind == "class":
        return f"{short(o)}({short(s)})"
    return f"{short(pred)}({short(s)}, {short(o)})"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dir", help="directory with drkg.owl, drkg.nt, heads.json and cases/")
    ap.add_argument("--report", help="write a JSON report here")
    ap.add_argument("--bench-md", help="append a timing table to this Markdown file (e.g. BENCHMARKS.md)")
    ap.add_argument("--limit", type=int, default=0, help="check at most this many cases (the first ones)")
    ap.add_argument("--sample", type=int, default=0,
                    help="check this many cases spread evenly over all of them (generated ones always included)")
    ap.add_argument("--negative-control", action="store_true",
                    help="also check that a case with one derived assertion removed is reported")
    ap.add_argument("--include", default="paper",
                    help="with --sample, also check every case whose name contains one of these comma-separated words")
    args = ap.parse_args()

    owlready2 = import_owlready()
    owl_path = os.path.join(args.dir, "drkg.owl")
    nt_path = os.path.join(args.dir, "drkg.nt")
    heads = {}
    heads_path = os.path.join(args.dir, "heads.json")
    if os.path.exists(heads_path):
        with open(heads_path, encoding="utf-8") as f:
            heads = json.load(f)

    failed = passed = 0
    ignored = check_no_ignored_rules(owlready2, nt_path)
    if ignored:
        failed += 1
        print(f"FAIL rule check: Pellet ignores {len(ignored)} rule(s):")
        for line in ignored:
            print("    " + line)
    else:
        passed += 1
        print("ok   rule check: Pellet applies every rule of drkg.nt")

    case_dirs = sorted(d for d in glob.glob(os.path.join(args.dir, "cases", "*")) if os.path.isdir(d))
    if args.sample and len(case_dirs) > args.sample:
        words = [w for w in args.include.split(",") if w]
        generated = [d for d in case_dirs if os.path.basename(d).startswith("generated-")
                     or any(w in os.path.basename(d) for w in words)]
        rest = [d for d in case_dirs if d not in generated]
        room = max(args.sample - len(generated), 0)
        step = len(rest) / room if room else 0
        case_dirs = generated + [rest[int(i * step)] for i in range(room)]
    if args.limit:
        case_dirs = case_dirs[: args.limit]
    results = []
    for d in case_dirs:
        name = os.path.basename(d)
        with open(os.path.join(d, "case.json"), encoding="utf-8") as f:
            case = json.load(f)
        ns = case["namespace"]
        in_scene = lambda iri, ns=ns: isinstance(iri, str) and iri.startswith(ns)
        native = native_assertions(os.path.join(d, "closure.jsonl"), in_scene)
        result = {"case": name, "native_assertions": len(native), "native_us": case.get("native_us"),
                  "facts": case.get("facts"), "individuals": case.get("individuals")}
        derivations = {}
        if os.path.exists(os.path.join(d, "derivations.json")):
            with open(os.path.join(d, "derivations.json"), encoding="utf-8") as f:
                derivations = json.load(f)
        consistent = case.get("consistent", True)
        try:
            t0 = time.perf_counter()
            world, seconds = run_pellet(owlready2, owl_path, os.path.join(d, "facts.nt"))
        except owlready2.OwlReadyInconsistentOntologyError as e:
            seconds = time.perf_counter() - t0
            if not consistent:
                passed += 1
                result.update(status="ok", pellet_s=seconds, note="inconsistent in both")
                results.append(result)
                print(f"ok   {name}: inconsistent in both (Pellet {seconds:.2f} s)")
                continue
            result.update(status="inconsistent", error=str(e)[:2000])
            results.append(result)
            failed += 1
            print(f"FAIL {name}: Pellet finds the ontology plus the facts inconsistent; the native closure does not")
            continue
        except Exception as e:  # a Java or parse error: report it with the case
            result.update(status="error", error=f"{type(e).__name__}: {e}"[:2000])
            results.append(result)
            failed += 1
            print(f"FAIL {name}: {type(e).__name__}: {e}")
            continue
        pellet = pellet_assertions(world, in_scene)
        only_native = sorted(native - pellet, key=str)
        only_pellet = sorted(pellet - native, key=str)
        result.update(pellet_s=seconds, pellet_assertions=len(pellet),
                      only_native=[dict(assertion=show(a), why=explain(a, heads, derivations, True)) for a in only_native],
                      only_pellet=[dict(assertion=show(a), why=explain(a, heads, derivations, False)) for a in only_pellet])
        if not consistent:
            failed += 1
            result["status"] = "mismatch"
            results.append(result)
            print(f"FAIL {name}: the native closure is inconsistent, Pellet finds it consistent")
            continue
        native_ms = (case.get("native_us") or 0) / 1000.0
        if only_native or only_pellet:
            failed += 1
            result["status"] = "mismatch"
            print(f"FAIL {name}: {len(only_native)} only in the native closure, {len(only_pellet)} only in Pellet's "
                  f"({len(native)} native assertions, Pellet {seconds:.2f} s)")
            for label, items, native_side in (("only native", only_native, True), ("only Pellet", only_pellet, False)):
                for a in items[:25]:
                    print(f"    {label}: {show(a)} — {explain(a, heads, derivations, native_side)}")
                if len(items) > 25:
                    print(f"    ... and {len(items) - 25} more")
        else:
            passed += 1
            result["status"] = "ok"
            native_text = f"native {native_ms:.3f} ms, " if case.get("native_us") else ""
            print(f"ok   {name}: {len(native)} assertions agree ({native_text}Pellet {seconds:.2f} s)")
        results.append(result)

    if args.negative_control:
        ok, message = negative_control(args.dir)
        passed, failed = (passed + 1, failed) if ok else (passed, failed + 1)
        print(f"{'ok  ' if ok else 'FAIL'} negative control: {message}")
    if args.report:
        with open(args.report, "w", encoding="utf-8") as f:
            json.dump({"ignored_rules": ignored, "cases": results}, f, indent=2)
    if args.bench_md:
        append_benchmarks(args.bench_md, results)
    print(f"conformance: {passed} passed, {failed} failed")
    sys.exit(1 if failed else 0)


def negative_control(root):
    """The harness must fail when the native closure misses a derived assertion: drop one from a
    copy of a case and check that a run on the copy reports it."""
    import shutil
    import tempfile
    for d in sorted(glob.glob(os.path.join(root, "cases", "test-*"))):
        path = os.path.join(d, "derivations.json")
        if not os.path.exists(path):
            continue
        with open(path, encoding="utf-8") as f:
            derivations = json.load(f)
        victim = next((k for k, rules in derivations.items()
                       if any(not r.startswith("(") for r in rules)), None)
        if victim is None:
            continue
        tmp = tempfile.mkdtemp(prefix="drkl-negative-control-")
        try:
            for name in ("drkg.owl", "drkg.nt", "heads.json"):
                shutil.copy(os.path.join(root, name), tmp)
            case = os.path.join(tmp, "cases", os.path.basename(d))
            shutil.copytree(d, case)
            with open(os.path.join(case, "closure.jsonl"), encoding="utf-8") as f:
                lines = [l for l in f.read().splitlines() if l and json.loads(l) != json.loads(victim)]
            with open(os.path.join(case, "closure.jsonl"), "w", encoding="utf-8") as f:
                f.write("\n".join(lines) + "\n")
            proc = subprocess.run([sys.executable, os.path.abspath(__file__), tmp],
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT, check=False)
            out = proc.stdout.decode("utf-8", "replace")
            a = json.loads(victim)
            expected = show((a["kind"], a["predicate"], a["subject"], a["object"]))
            ok = proc.returncode == 1 and f"only Pellet: {expected}" in out
            return ok, f"dropping {expected} from {os.path.basename(d)} is {'reported' if ok else 'NOT reported'}"
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    return False, "no test case with a rule-derived assertion to drop"


def append_benchmarks(path, results):
    timed = [r for r in results if r.get("pellet_s") is not None and r.get("native_us")]
    if not timed:
        return
    lines = [
        "",
        f"## Pellet vs native closure, per scene ({datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC)",
        "",
        f"Measured in one run of `tools/conformance/run.sh` on {platform.machine()} with {os.cpu_count()} CPU(s). "
        "Pellet: owlready2 0.49 `sync_reasoner_pellet` with property and data-property inference (wall time, "
        "JVM start included). Native: the closure time reported by the case generator (see its header).",
        "",
        "| case | facts | individuals | closure assertions | native (ms) | Pellet (s) | Pellet / native |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in timed:
        native_s = r["native_us"] / 1e6
        lines.append(f"| {r['case']} | {r.get('facts') or ''} | {r.get('individuals') or ''} | {r['native_assertions']} | "
                     f"{native_s * 1000:.3f} | {r['pellet_s']:.2f} | {r['pellet_s'] / native_s:,.0f}× |")
    total_native = sum(r["native_us"] for r in timed) / 1e6
    total_pellet = sum(r["pellet_s"] for r in timed)
    lines.append(f"| **all {len(timed)}** | | | | {total_native * 1000:.3f} | {total_pellet:.2f} | "
                 f"{total_pellet / total_native:,.0f}× |")
    with open(path, "a", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
