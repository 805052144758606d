//! The long form of every diagnostic code, for `drklc explain CODE`: what it means, an
//! example that triggers it, and the fix.

use super::Code;

pub struct Explanation {
    pub summary: &'static str,
    pub example: &'static str,
    pub fix: &'static str,
}

pub fn explain(code: Code) -> Explanation {
    let (summary, example, fix) = match code {
        Code::E0001 => (
            "The text does not follow DRKL's grammar. The parser reports the first problem in each \
             item (module, const, rule or test) and carries on with the next item, so one missing \
             brace costs only the item it is in. Every file starts with `module NAME`. A predicate or \
             function and its `(` are written together (`speed(a @ f)`): after a space, `(` opens a \
             new expression, which lets a body line start with `(`.",
            "event rule hard_braking {\n    a: Vehicle\n    f: Frame\n    acceleration(a @ f) < -4 m/s^2\n=> HardBraking(a @ f)      // the body's `}` is missing",
            "Write what the message expects at the marked place; here, close the body with `}` before `=>`.",
        ),
        Code::E0002 => (
            "An expression nests more than 64 levels deep. Each `(...)`, function call, `-` and binary \
             operator is one level (`a + b + c` is two). The compiler's stages work through \
             expressions level by level; the limit keeps them within their stack whatever the input. \
             `let`s do not add up: each is its own expression, however long a chain of them. Rules \
             written by hand nest a handful of levels.",
            "    gap(a @ f) < ((((((((((...(2 m)...))))))))))     // E0002: 65 or more pairs",
            "Name a part of the expression with `let` (`let part = ...`) and use `part` in its place.",
        ),
        Code::E0101 => (
            "A name is not known: a class, property or individual that the ontology does not declare, \
             a function that is neither a built-in nor a data property, or a rule named by a test's `by`. \
             The help suggests the closest known name.",
            "event rule r {\n    a: Vehicel            // E0101: unknown class `Vehicel`\n    ...",
            "Correct the spelling (`Vehicle`), or declare the term in the ontology (ontology/*.ofn).",
        ),
        Code::E0102 => (
            "A term is used as the wrong kind: a data property as a condition or an object property, \
             a class as a function, an individual as a predicate, a data property without its subject.",
            "relation rule r {\n    a: Vehicle\n    f: Frame\n    speed(a @ f)          // E0102: a data property is a function of its subject\n} => ...",
            "Use data properties inside comparisons (`speed(a @ f) > 1 m/s`), classes as `Class(x)`, \
             object properties as `prop(x, y)`.",
        ),
        Code::E0103 => (
            "An atom or function has the wrong number of arguments: classes take one, properties two \
             (one when a data property is used as a function), `abs/round/floor/ceil` one, `pow` two \
             with a literal integer exponent, `min/max` two in the same unit.",
            "    Vehicle(a, b)         // E0103: a class takes 1 argument",
            "Give the number of arguments the help shows.",
        ),
        Code::E0104 => (
            "A unit is not one DRKL knows. Units are products of m, s, kg and rad with integer powers \
             (`m/s^2`, `rad/s`, `1/m`); km, cm, h, ms, deg and g are accepted and converted to SI. The same \
             code reports a data property whose `drkg:unit` annotation in the ontology is not a unit.",
            "const slow = 10 kmh         // E0104: unknown unit `kmh`",
            "Write the unit in DRKL syntax: `10 km/h`.",
        ),
        Code::E0201 => (
            "A variable is used that the rule (or test) never binds: not declared with `x: Class`, not \
             bound by `let`, not a constant and not an individual of the ontology.",
            "event rule r {\n    a: Vehicle\n    f: Frame\n    speed(b @ f) > 1 m/s   // E0201: unknown variable `b`\n} => Moving(a @ f)",
            "Declare the variable (`b: Vehicle`) or correct the name.",
        ),
        Code::E0202 => (
            "Every entity variable of a rule is declared exactly once with `x: Class`. This code reports \
             a second declaration (or a `let` reusing a name), and a variable used in a class atom `Car(x)` \
             without a declaration.",
            "    a: Vehicle\n    a: Car                // E0202: declared twice",
            "Declare once; add further classes as atoms: `a: Vehicle` and `Car(a)`.",
        ),
        Code::E0203 => (
            "The subject of a property does not fit the property's domain in the ontology: its declared \
             class is neither a subclass nor a superclass of the domain.",
            "    l: Lane\n    p: Pedestrian\n    in_lane(l, p)         // E0203 if the domain of in_lane is TrafficParticipant",
            "Swap the arguments or use a variable of the domain's class.",
        ),
        Code::E0204 => (
            "The object of an object property does not fit the property's range in the ontology.",
            "    a: Vehicle\n    b: Vehicle\n    in_lane(a, b)         // E0204: the range of in_lane is Lane",
            "Use a variable of the range's class as the second argument.",
        ),
        Code::E0205 => (
            "States and entities are mixed up. `x @ f` is the state of entity `x` at frame `f`: `f` must \
             be a frame variable (its class is Frame or a subclass) and `x` an entity variable. Time-indexed \
             properties and event classes apply to states (`speed(x @ f)`), others to entities \
             (`poses_risk_to(a, b)`).",
            "    a: Vehicle\n    f: Frame\n    speed(a) > 1 m/s      // E0205: speed applies to a state",
            "Write `speed(a @ f)`; for an entity-level property drop the `@ f`.",
        ),
        Code::E0301 => (
            "Units do not match. `+`, `-` and comparisons need both sides in the same dimension; `*` and \
             `/` multiply and divide dimensions; `pow(x, n)` multiplies them by `n`. A number without a \
             unit is dimensionless, except `0`, which fits any unit. The help names the unit that fits.",
            "    acceleration(a @ f) < -3 m/s     // E0301: m/s^2 compared with m/s\n    speed(a @ f) > 2                 // E0301: `2` has no unit; write `2 m/s`",
            "Write the literal in the unit of the other side (`-3 m/s^2`), or fix the computation, e.g. \
             divide a distance by a speed to get a time.",
        ),
        Code::E0302 => (
            "Arithmetic or an ordering comparison is applied to something that is not a number: an entity, \
             a state, a class, an object property, or a data property whose values are not numbers. \
             Entities can only be compared with `==` and `!=`.",
            "    a: Vehicle\n    b: Vehicle\n    a < b                 // E0302",
            "Compare numbers, e.g. `speed(a @ f) < speed(b @ f)`, or entities with `a != b`.",
        ),
        Code::E0401 => (
            "A variable of the rule's head is not bound by its body. Rules must be DL-safe (as SWRL in \
             Pellet requires): every head variable appears in a class or property atom of the body.",
            "risk rule r ... {\n    a: Vehicle\n    f: Frame\n    HardBraking(a @ f)\n} => poses_risk_to(a, ego)   // E0401: `ego` is not bound",
            "Declare the variable in the body (`ego: EgoVehicle`) and relate it to the others.",
        ),
        Code::E0402 => (
            "An input of a built-in (a `let`, an arithmetic operation or a comparison) is not bound by the \
             body's atoms, e.g. a `let` defined in terms of itself.",
            "    let a = b + 1 s\n    let b = a - 1 s       // E0402: the two lets depend on each other",
            "Compute each value from data properties of declared variables, without cycles.",
        ),
        Code::E0501 => (
            "A `{placeholder}` in a rule's `describe` template names no variable of the rule. Placeholders \
             name entity variables and `let` variables; at run time they render as the entity's display \
             name or the number with its unit.",
            "    describe \"{leed} brakes hard\"   // E0501: no variable `leed`",
            "Use a variable of the rule: `{lead}`.",
        ),
        Code::E0601 => (
            "A risk rule must conclude `poses_risk_to(source, target)`; that is what makes it a risk rule \
             and what the evidence extraction reads.",
            "risk rule r ... {\n    ...\n} => HardBraking(a @ f)   // E0601",
            "Conclude `poses_risk_to(a, ego)`, or make the rule an `event rule`.",
        ),
        Code::E0602 => (
            "A risk rule needs `type T`, where `T` is an individual of the ontology's class `RiskType`. \
             The code reports a missing type, an unknown one, a non-risk-type individual, or a second `type`.",
            "risk rule r\n    category vehicle_interaction\n    describe \"...\"\n{ ... } => poses_risk_to(a, b)   // E0602: no `type`",
            "Add `type lead_vehicle_braking_risk` (one of the RiskType individuals) after the name.",
        ),
        Code::E0603 => (
            "A risk rule needs `category C`, where `C` is an individual of the ontology's class `RiskCategory`.",
            "risk rule r\n    type lead_vehicle_braking_risk\n    category vehicle_interactoin      // E0603: unknown category",
            "Use one of the RiskCategory individuals, e.g. `category vehicle_interaction`.",
        ),
        Code::E0604 => (
            "A risk rule needs `describe \"...\"`: the template from which the human-readable risk \
             description is rendered.",
            "risk rule r\n    type t\n    category c\n{ ... } => poses_risk_to(a, b)   // E0604",
            "Add `describe \"{a} is too close to {b}\"`.",
        ),
        Code::E0605 => (
            "The head does not fit the rule's kind: an event rule concludes classes, a relation rule \
             concludes object or data properties (but not `poses_risk_to`, which risk rules conclude), \
             and only risk rules carry `type` and `category`.",
            "event rule r { ... } => ahead_of(a, b)   // E0605: a property in an event rule",
            "Change the rule's kind (`relation rule`) or its conclusion.",
        ),
        Code::E0701 => (
            "Two rules, constants or tests of the rule base have the same name. Names are global across \
             every file, because rules are identified by name in the IR, the SWRL output and the evidence.",
            "event rule hard_braking { ... } => ...\nevent rule hard_braking { ... } => ...   // E0701",
            "Rename one of them.",
        ),
        Code::E0702 => (
            "A test's `facts` give one subject two different values of a functional data property \
             (one value per subject, as `speed` of a state). The test's closure would be \
             inconsistent, and which value a rule saw would be arbitrary.",
            "    car1 @ f0 { speed = 3 m/s, speed = 5 m/s }   // E0702",
            "Keep one value, or give the other to another state: `car1 @ f_1 { speed = 5 m/s }`.",
        ),
        Code::E0801 => (
            "The function is not a built-in that Pellet evaluates, so the SWRL backend could not emit the \
             rule and the two backends would disagree. Available: + - * /, abs, pow with an integer \
             exponent, round, floor, ceil, min and max of two values, and comparisons. There is no \
             sqrt, trigonometry, string or date built-in.",
            "    sqrt(pow(dx(a @ f), 2) + pow(dy(a @ f), 2)) < 5 m   // E0801",
            "Compare squares instead of roots (`pow(dx(a @ f), 2) + pow(dy(a @ f), 2) < pow(5 m, 2)`), \
             write two comparisons, or let the scene adapter compute the value.",
        ),
        Code::E0901 => (
            "An axiom of the ontology lies outside the OWL 2 RL fragment that DRKL turns into rules \
             (subclass, equivalent named classes, subproperty, inverse, symmetric, transitive, chains, \
             domain, range, disjointness, functional data properties). Both reasoners must agree, so \
             such axioms are rejected rather than ignored.",
            "SubClassOf(drkg:Vehicle ObjectUnionOf(drkg:Car drkg:Truck))   // E0901: union on the right",
            "Rewrite the axiom in the fragment (e.g. `SubClassOf(drkg:Car drkg:Vehicle)`), or remove it.",
        ),
        Code::E0902 => (
            "An ontology file cannot be read or is not valid OWL 2 functional syntax.",
            "Declaration(Class(drkg:Vehicle)         // E0902: unbalanced parenthesis",
            "Fix the file at the reported place; Protégé can open and re-save it.",
        ),
        Code::E0903 => (
            "The generated rule descriptions in descriptions/ are older than the rules they describe.",
            "(after editing a rule in rules-src/ without rebuilding)",
            "Run `drklc build` and commit the regenerated descriptions.",
        ),
        Code::E0904 => (
            "The join planner's statistics file (the `statistics` key of drkl.toml) is not valid JSON, or not \
             a statistics file of the format this compiler reads. Statistics only order the atoms of each \
             rule; they never change what the rules derive.",
            "(a hand edit that broke the JSON, or a file from another version)",
            "Regenerate it with `drkl statistics SCENES… -o FILE` (this repository: `drkl statistics \
             --synthetic 40 -o rules-src/join-statistics.json`), or remove the `statistics` key to plan \
             without it.",
        ),
        Code::W0101 => (
            "A literal with a unit appears in the body of a risk rule. Risk thresholds are named constants \
             with a source, so that they are reviewed and can be tuned in one place.",
            "    thw < 2.0 s           // W0101",
            "Declare `const lead_braking_thw = 2.0 s source \"RISK_CATALOGUE ...\"` and write `thw < lead_braking_thw`.",
        ),
        Code::W0901 => (
            "The statistics file names predicates the rule base does not declare, lacks some it declares, or \
             gives a predicate the wrong number of columns: the ontology changed since it was measured. \
             Plans still work; predicates without a measurement are planned as rare.",
            "(after adding, renaming or removing a class or property in ontology/)",
            "Regenerate it with `drkl statistics SCENES… -o FILE` over scenes like those you run (this \
             repository: `drkl statistics --synthetic 40 -o rules-src/join-statistics.json`).",
        ),
        Code::W0102 => (
            "A variable is declared or bound but never used. A declaration still requires such an entity \
             to exist, which is rarely intended.",
            "    b: Vehicle            // W0102 if `b` appears nowhere else",
            "Remove it, or name it with a leading underscore (`_b`) to keep the existence condition.",
        ),
        Code::W0103 => (
            "A risk rule has no doc comment. The doc comment says what the risk is for the people who \
             review the rule base, and becomes the rule's `rdfs:comment` in drkg.owl and the text of its \
             description. It is the run of `///` lines directly above the rule (blank lines may sit \
             between them); a plain `//` line ends the run, so the `///` lines above it are plain \
             comments, and `////` is a plain comment.",
            "// Lead vehicle brakes hard.          <- a plain comment: W0103\nrisk rule lead_hard_braking\n    ...",
            "Write `/// Lead vehicle brakes hard while the ego follows closely.` directly above \
             `risk rule`, with no plain `//` line in between.",
        ),
        Code::W0104 => (
            "Two or more comparisons of one value with numbers leave no number that meets them \
             all, so the rule never fires: a comparison turned round or a mistyped threshold. A \
             value is a data property of a term or a `let`; `let v = speed(a @ f)` and \
             `speed(a @ f)` are one value.",
            "    speed(a @ f) < 3 m/s\n    speed(a @ f) > 5 m/s   // W0104",
            "Turn the wrong comparison round, or fix the threshold.",
        ),
    };
    Explanation {
        summary,
        example,
        fix,
    }
}

/// The text `drklc explain` prints.
pub fn render(code: Code) -> String {
    let e = explain(code);
    format!(
        "{code}: {title}\n\n{summary}\n\nExample:\n\n{example}\n\nFix: {fix}\n",
        code = code.as_str(),
        title = code.title(),
        summary = wrap(e.summary, 92),
        example = e
            .example
            .lines()
            .map(|l| format!("    {l}"))
            .collect::<Vec<_>>()
            .join("\n"),
        fix = wrap(e.fix, 92),
    )
}

fn wrap(text: &str, width: usize) -> String {
    let mut out = String::new();
    let mut line = 0;
    for word in text.split_whitespace() {
        if line > 0 && line + 1 + word.len() > width {
            out.push('\n');
            line = 0;
        } else if line > 0 {
            out.push(' ');
            line += 1;
        }
        out.push_str(word);
        line += word.len();
    }
    out
}
