package org.uast.modelhandler;

import java.nio.file.Path;
import java.util.ArrayList;
import java.util.LinkedHashSet;
import java.util.List;
import java.util.Map;
import java.util.Optional;
import java.util.Set;
import java.util.regex.Matcher;
import java.util.regex.Pattern;

import org.eclipse.ocl.ParserException;
import org.eclipse.ocl.expressions.OCLExpression;
import org.eclipse.ocl.expressions.PropertyCallExp;
import org.eclipse.ocl.uml.OCL;
import org.eclipse.uml2.uml.Classifier;
import org.eclipse.uml2.uml.Constraint;
import org.eclipse.uml2.uml.InstanceSpecification;
import org.eclipse.uml2.uml.Property;
import org.jspecify.annotations.Nullable;

/**
 * Constraints Evaluator: real Eclipse OCL (UML binding) on the instance model. Each constraint is parsed once and
 * evaluated many times; {@code oclIsInState} is answered from the current flattened state; a constraint applies in
 * the states its expression names (everywhere when it names none); {@code false} and {@code invalid}/{@code null}
 * are reported apart (a key missing from the sample gives undefined).
 */
public final class ConstraintEvaluator {
    private final DomainModel model;
    private final FlatMachine flat;
    private final InstanceModel instances;
    private final OCL ocl;
    private final OclBinding.CurrentState current = new OclBinding.CurrentState();
    private final List<Compiled> constraints;
    private final Map<String, Compiled> guards = new java.util.HashMap<>();
    private final List<String> constraintsFiles;
    private final Margins margins;

    /**
     * A parsed constraint.
     *
     * @param file   the constraint file it was read from
     * @param states the flattened states it applies in; empty means every state
     * @param keys   the flight-data keys it reads
     */
    public record Compiled(String id, String context, String text, String file, int line, int column, Set<String> states,
            Set<String> namedStates, List<String> keys, List<Property> properties, OCL.Query query,
            InstanceSpecification self) {
    }

    /** The outcome of one sample: failed and undefined constraint ids, and the evaluation time. */
    public record Result(List<String> failed, List<String> undefined, double micros) {
    }

    /**
     * The outcome of one sample and the signed margin of each constraint that applies (see {@link Margins}):
     * {@code > 0} satisfied, {@code < 0} violated, null where undefined; in constraint order.
     */
    public record MarginResult(Result verdicts, Map<String, @Nullable Double> margins) {
    }

    /** Compiles the invariants of every file, in order; ids are unique across the files. */
    public ConstraintEvaluator(DomainModel model, FlatMachine flat, InstanceModel instances, List<Path> constraintsFiles) {
        this(model, flat, instances, constraintsFiles, OclDocument.read(constraintsFiles));
    }

    ConstraintEvaluator(DomainModel model, FlatMachine flat, InstanceModel instances, List<Path> files,
            List<OclDocument.Invariant> invariants) {
        this.model = model;
        this.flat = flat;
        this.instances = instances;
        this.constraintsFiles = files.stream().map(Path::toString).toList();
        this.ocl = OCL.newInstance(new OclBinding.Factory(model, OclBinding.stateNames(flat), current));
        List<Diagnostic> problems = new ArrayList<>();
        List<Compiled> out = new ArrayList<>();
        for (OclDocument.Invariant inv : invariants) {
            try {
                out.add(compile(inv));
            } catch (ModelException e) {
                problems.addAll(e.diagnostics());
            }
        }
        if (!problems.isEmpty()) {
            throw new ModelException(problems);
        }
        this.constraints = List.copyOf(out);
        this.margins = new Margins(ocl.getEnvironment(), constraints, this::keyOf);
    }

    public List<Compiled> constraints() {
        return constraints;
    }

    /** The constraint files, in the order their invariants were read. */
    public List<String> constraintsFiles() {
        return constraintsFiles;
    }

    private Compiled compile(OclDocument.Invariant inv) {
        DomainModel.DomainClass context = contextClass(inv);
        OCL.Helper helper = ocl.createOCLHelper();
        helper.setContext(context.type());
        Constraint constraint;
        try {
            constraint = helper.createInvariant(inv.body());
        } catch (ParserException e) {
            throw new ModelException(parseError(inv, e));
        }
        @SuppressWarnings("unchecked")
        OCLExpression<Classifier> body = ((org.eclipse.ocl.utilities.ExpressionInOCL<Classifier, ?>)
                constraint.getSpecification()).getBodyExpression();
        Set<String> named = OclBinding.referredStates(body);
        Set<String> states = new LinkedHashSet<>();
        named.forEach(n -> states.addAll(flat.statesWhere(n)));
        List<Property> properties = new ArrayList<>();
        List<String> keys = new ArrayList<>();
        for (var it = body.eAllContents(); it.hasNext();) {
            if (it.next() instanceof PropertyCallExp<?, ?> pc && pc.getReferredProperty() instanceof Property p) {
                properties.add(p);
                Classifier owner = pc.getSource() == null ? null : (Classifier) pc.getSource().getType();
                keyOf(owner, p).filter(k -> !keys.contains(k)).ifPresent(keys::add);
            }
        }
        return new Compiled(inv.id(), context.name(), inv.body(), inv.file(), inv.line(), inv.column(), Set.copyOf(states),
                named, List.copyOf(keys), List.copyOf(properties), ocl.createQuery(constraint), instances.instanceOf(context));
    }

    Optional<String> keyOf(@Nullable Classifier owner, Property p) {
        return model.observations().stream()
                .filter(o -> o.property() == p && (owner == null || o.owner().type() == owner))
                .map(DomainModel.Observation::key).findFirst();
    }

    /** The context by class name, else by stereotype name: the class carrying that stereotype. */
    private DomainModel.DomainClass contextClass(OclDocument.Invariant inv) {
        String name = inv.context() == null ? "" : inv.context().replaceAll(".*::", "");
        Optional<DomainModel.DomainClass> byName = model.domainClass(name);
        if (byName.isPresent()) {
            return byName.get();
        }
        List<DomainModel.DomainClass> carriers = model.classes().stream()
                .filter(c -> c.stereotypes().stream().anyMatch(s -> Loader.selfAndGenerals(s).stream()
                        .anyMatch(g -> name.equals(g.getName()))))
                .toList();
        if (carriers.size() == 1) {
            return carriers.get(0);
        }
        String why = carriers.isEmpty() ? "unknown context " + name + ": no class or stereotype of that name in "
                + model.root().getName() : "ambiguous context " + name + ": carried by " + carriers.stream().map(DomainModel.DomainClass::name).toList();
        throw new ModelException(Diagnostic.error(inv.file(), inv.line(), inv.column(), why, inv.id()));
    }

    private static final Pattern POSITION = Pattern.compile("^(\\d+):(\\d+)(?::(\\d+):(\\d+))?\\s*(.*)$", Pattern.DOTALL);

    /**
     * Maps OCL's "line:col" to the constraint file and strips it from the message. The helper parses
     * {@code "inv:\n" + body}, so the body's first line is OCL's line 2.
     */
    private static Diagnostic parseError(OclDocument.Invariant inv, ParserException e) {
        String message = e.getMessage() == null ? "OCL parse error" : e.getMessage();
        org.eclipse.emf.common.util.Diagnostic d = e.getDiagnostic();
        if (d != null && !d.getChildren().isEmpty()) {
            message = d.getChildren().get(0).getMessage();
        }
        int line = inv.line();
        int col = inv.column();
        Matcher m = POSITION.matcher(message.strip());
        if (m.matches()) {
            int relLine = Integer.parseInt(m.group(1));
            int relCol = Integer.parseInt(m.group(2));
            int bodyLine = Math.max(1, relLine - 1);
            line = inv.line() + bodyLine - 1;
            col = bodyLine == 1 ? inv.column() + relCol - 1 : relCol;
            message = m.group(5);
        }
        return Diagnostic.error(inv.file(), line, col, "OCL: " + message.strip(), inv.id());
    }

    // ---- evaluation -------------------------------------------------------------------------------------------

    /** Evaluates the constraints that apply in {@code state} on one sample. */
    public Result evaluate(String state, Map<String, Double> sample) {
        return evaluate(state, sample, null);
    }

    /** As {@link #evaluate}, in the same single Eclipse OCL pass per constraint, with each constraint's margin. */
    public MarginResult evaluateMargins(String state, Map<String, Double> sample) {
        Map<String, @Nullable Double> out = new java.util.LinkedHashMap<>();
        Result verdicts = evaluate(state, sample, out);
        return new MarginResult(verdicts, java.util.Collections.unmodifiableMap(out));
    }

    /** Each flight-data key's scale, by which its margins are divided (see {@link Margins}). */
    public Map<String, Double> marginScales() {
        return margins.scales();
    }

    private Result evaluate(String state, Map<String, Double> sample, @Nullable Map<String, @Nullable Double> marginsOut) {
        FlatMachine.FlatState s = state(state);
        InstanceModel.validate(sample, "sample");
        long t0 = System.nanoTime();
        instances.populate(sample);
        current.set(s);
        List<String> failed = new ArrayList<>();
        List<String> undefined = new ArrayList<>();
        for (Compiled c : constraints) {
            if (!c.states().isEmpty() && !c.states().contains(s.name())) {
                continue;
            }
            Object value;
            if (marginsOut == null) {
                value = c.query().evaluate(c.self());
            } else {
                Margins.Outcome outcome = margins.evaluate(c);
                value = outcome.value();
                marginsOut.put(c.id(), outcome.margin());
            }
            if (Boolean.FALSE.equals(value)) {
                failed.add(c.id());
            } else if (!Boolean.TRUE.equals(value)) {
                undefined.add(c.id());
            }
        }
        return new Result(List.copyOf(failed), List.copyOf(undefined), (System.nanoTime() - t0) / 1000.0);
    }

    /**
     * The target of {@code event} from {@code state}: guards are evaluated on the sample, the first that holds
     * wins, then an {@code else} branch; null when no guard holds (the vehicle stays in its state).
     */
    public @Nullable String resolve(String state, String event, Map<String, Double> sample) {
        FlatMachine.FlatState s = state(state);
        List<FlatMachine.FlatTransition> options = flat.outgoing(s.name(), event);
        if (options.isEmpty()) {
            boolean known = model.events().stream().anyMatch(e -> e.name().equals(event));
            throw new ModelException(Diagnostic.error("request", 0, 0, known ? "no transition on " + event + " from " + s.name()
                    : "unknown event " + event, event));
        }
        InstanceModel.validate(sample, "sample");
        instances.populate(sample);
        current.set(s);
        FlatMachine.FlatTransition otherwise = null;
        for (FlatMachine.FlatTransition t : options) {
            if (t.guard() == null) {
                return t.target();
            }
            if (t.guard().strip().equals("else")) {
                otherwise = t;
                continue;
            }
            if (Boolean.TRUE.equals(guard(t).query().evaluate(guard(t).self()))) {
                return t.target();
            }
        }
        return otherwise == null ? null : otherwise.target();
    }

    private Compiled guard(FlatMachine.FlatTransition t) {
        return guards.computeIfAbsent(t.guard(), text -> {
            DomainModel.DomainClass ctx = machineContext();
            ModelSet.Location at = t.origin() == null ? ModelSet.Location.UNKNOWN : model.modelSet().locate(t.origin());
            return compile(new OclDocument.Invariant("guard", ctx.name(), text, Math.max(at.line(), 1), Math.max(at.column(), 1),
                    at.file(model.modelFile())));
        });
    }

    /** Guards are written on the class that owns the state machine, else on the first domain class. */
    private DomainModel.DomainClass machineContext() {
        Object owner = model.machine().getContext();
        return model.classes().stream().filter(c -> c.type() == owner).findFirst().orElse(model.classes().get(0));
    }

    /** Parses every guard now, so that a bad guard is reported by {@code check} rather than in flight. */
    public List<Diagnostic> checkGuards() {
        List<Diagnostic> out = new ArrayList<>();
        for (FlatMachine.FlatTransition t : flat.transitions()) {
            if (t.guard() != null && !t.guard().strip().equals("else")) {
                try {
                    guard(t);
                } catch (ModelException e) {
                    out.addAll(e.diagnostics());
                }
            }
        }
        return out;
    }

    FlatMachine.FlatState state(String name) {
        Optional<FlatMachine.FlatState> s = flat.state(name);
        if (s.isPresent()) {
            return s.get();
        }
        Set<String> where = flat.statesWhere(name);
        if (where.size() == 1) {
            return flat.state(where.iterator().next()).orElseThrow();
        }
        throw new ModelException(Diagnostic.error("request", 0, 0, where.isEmpty() ? "unknown state " + name
                : "ambiguous state " + name + ": it holds in " + where, name));
    }
}
