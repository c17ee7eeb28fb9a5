package org.uast.modelhandler;

import java.util.ArrayList;
import java.util.IdentityHashMap;
import java.util.LinkedHashMap;
import java.util.List;
import java.util.Map;
import java.util.Optional;
import java.util.function.BiFunction;

import org.eclipse.emf.ecore.EObject;
import org.eclipse.ocl.Environment;
import org.eclipse.ocl.EvaluationEnvironment;
import org.eclipse.ocl.EvaluationHaltedException;
import org.eclipse.ocl.EvaluationVisitor;
import org.eclipse.ocl.EvaluationVisitorDecorator;
import org.eclipse.ocl.expressions.IfExp;
import org.eclipse.ocl.expressions.IntegerLiteralExp;
import org.eclipse.ocl.expressions.LetExp;
import org.eclipse.ocl.expressions.OCLExpression;
import org.eclipse.ocl.expressions.OperationCallExp;
import org.eclipse.ocl.expressions.PropertyCallExp;
import org.eclipse.ocl.expressions.RealLiteralExp;
import org.eclipse.ocl.expressions.VariableExp;
import org.eclipse.ocl.utilities.PredefinedType;
import org.eclipse.uml2.uml.CallOperationAction;
import org.eclipse.uml2.uml.Class;
import org.eclipse.uml2.uml.Classifier;
import org.eclipse.uml2.uml.Constraint;
import org.eclipse.uml2.uml.EnumerationLiteral;
import org.eclipse.uml2.uml.Operation;
import org.eclipse.uml2.uml.Package;
import org.eclipse.uml2.uml.Parameter;
import org.eclipse.uml2.uml.Property;
import org.eclipse.uml2.uml.SendSignalAction;
import org.eclipse.uml2.uml.State;
import org.jspecify.annotations.Nullable;

/**
 * Quantitative OCL: beside its Boolean verdict, each constraint gets a signed margin, the robustness of
 * falsification tools (S-TaLiRo, Breach, RTAMT) carried over to OCL: {@code > 0} satisfied, {@code < 0} violated,
 * its magnitude the normalised distance to the boundary. It is defined on the Eclipse OCL AST of the parsed
 * constraint:
 * <ul>
 * <li>{@code a < b}, {@code a <= b} → {@code b − a}; {@code a > b}, {@code a >= b} → {@code a − b};
 *     {@code a = b} → {@code −|a − b|}; {@code a <> b} → {@code |a − b|}; each divided by the scale of the
 *     flight-data keys the comparison reads ({@link #scale});</li>
 * <li>{@code and} → min, {@code or} → max, {@code implies} → max(−lhs, rhs), {@code xor} →
 *     max(min(lhs, −rhs), min(−lhs, rhs)), {@code not} → negation; {@code if} → the branch taken, {@code let} →
 *     its body;</li>
 * <li>any other Boolean ({@code oclIsInState}, {@code forAll}, a Boolean literal or property, a comparison of
 *     non-numbers) → ±{@link #DECIDED} by its value.</li>
 * </ul>
 * A sample exactly on a bound is at distance 0: its margin is {@code +}{@link #ON_BOUND} when the comparison
 * includes the bound ({@code <=}, {@code >=}, {@code =}) and {@code −}{@link #ON_BOUND} when it excludes it
 * ({@code <}, {@code >}, {@code <>}), so that the sign agrees with the verdict everywhere.
 * <p>
 * Nothing is re-implemented: the constraint is evaluated once by Eclipse OCL itself, through a decorator on its
 * evaluation visitor that records the value of each node the margin needs (the comparisons' operands and the
 * Boolean nodes above them). The verdict is the value Eclipse OCL returns; the margin is computed from the
 * recorded values. Where Eclipse OCL short-circuits ({@code false and x}, {@code true or x}, {@code false implies
 * x}) the skipped operand is then evaluated by the same visitor, in the same evaluation environment, so that the
 * margin is the exact min or max. An undefined value ({@code invalid}/{@code null}) has no margin; an operator
 * whose value OCL still defines ({@code false and invalid}) takes the margin of the operand that decided it, so
 * the margin is defined exactly where the verdict is.
 */
final class Margins {
    /** The magnitude given to a Boolean that has no numeric distance (oclIsInState, forAll, ...). */
    static final double DECIDED = 1000.0;
    /** The magnitude of a margin on the bound itself (distance 0), signed by whether the bound is included. */
    static final double ON_BOUND = 1e-9;

    /** The verdict Eclipse OCL returned and the margin (null where undefined). */
    record Outcome(@Nullable Object value, @Nullable Double margin) {
    }

    private final Environment<Package, Classifier, Operation, Property, EnumerationLiteral, Parameter, State,
            CallOperationAction, SendSignalAction, Constraint, Class, EObject> environment;
    private final Map<ConstraintEvaluator.Compiled, Plan> plans = new IdentityHashMap<>();
    private final Map<String, Double> scales;

    /**
     * Plans every constraint and derives the keys' scales from their bounds.
     *
     * @param keyOf the flight-data key a property call reads (owner class, property), if it reads one
     */
    Margins(Environment<Package, Classifier, Operation, Property, EnumerationLiteral, Parameter, State,
            CallOperationAction, SendSignalAction, Constraint, Class, EObject> environment,
            List<ConstraintEvaluator.Compiled> constraints, BiFunction<Classifier, Property, Optional<String>> keyOf) {
        this.environment = environment;
        Map<String, double[]> bounds = new LinkedHashMap<>();
        List<Compare> comparisons = new ArrayList<>();
        for (ConstraintEvaluator.Compiled c : constraints) {
            Planner planner = new Planner(keyOf);
            Node root = planner.node(c.query().getExpression());
            plans.put(c, new Plan(root, planner.slots));
            comparisons.addAll(planner.comparisons);
            planner.bounds.forEach((k, b) -> bounds.merge(k, b, Margins::union));
        }
        Map<String, Double> out = new LinkedHashMap<>();
        bounds.forEach((k, b) -> out.put(k, scaleOf(b[0], b[1])));
        this.scales = Map.copyOf(out);
        for (Compare cmp : comparisons) {
            cmp.scale = cmp.keys.stream().mapToDouble(k -> scales.getOrDefault(k, 1.0)).max().orElse(1.0);
        }
    }

    /** The smallest interval holding both {@code [lo, hi]} intervals. */
    private static double[] union(double[] x, double[] y) {
        return new double[] {Math.min(x[0], y[0]), Math.max(x[1], y[1])};
    }

    /**
     * A key's scale: the span of the constant bounds the constraints compare it against (max − min), so that a
     * margin of 1 is the key's whole constrained range and keys of different units compare; with one distinct
     * bound, its magnitude; 1 when that is 0 or the key is never compared with a constant.
     */
    private static double scaleOf(double lo, double hi) {
        double span = hi - lo;
        if (span > 0) {
            return span;
        }
        return Math.abs(lo) > 0 ? Math.abs(lo) : 1.0;
    }

    /** Each flight-data key's scale (keys never compared with a constant are absent: their scale is 1). */
    Map<String, Double> scales() {
        return scales;
    }

    /** Evaluates {@code c} on {@code self} as its query would, recording what the margin needs. */
    Outcome evaluate(ConstraintEvaluator.Compiled c) {
        Plan plan = plans.get(c);
        Object self = org.eclipse.ocl.internal.helper.HelperUtil.getConstraintContext(environment, c.self(),
                c.query().getExpression());
        @SuppressWarnings("unchecked")
        EvaluationEnvironment<Classifier, Operation, Property, Class, EObject> env =
                (EvaluationEnvironment<Classifier, Operation, Property, Class, EObject>) c.query().getEvaluationEnvironment();
        env.add(Environment.SELF_VARIABLE_NAME, self);
        try {
            Recorder recorder = new Recorder(environment.getFactory().createEvaluationVisitor(environment, env,
                    c.query().getExtentMap()), plan);
            Object value;
            try {
                value = recorder.visitExpression(c.query().getExpression());
            } catch (EvaluationHaltedException e) {
                value = environment.getOCLStandardLibrary().getInvalid();
            }
            return new Outcome(value, value instanceof Boolean ? plan.root.margin(recorder) : null);
        } finally {
            env.remove(Environment.SELF_VARIABLE_NAME);
        }
    }

    private record Plan(Node root, Map<OCLExpression<Classifier>, Integer> slots) {
    }

    /**
     * The values of one evaluation, by slot; {@link #UNSEEN} where Eclipse OCL did not visit the node. The nodes a
     * margin reads are recorded as Eclipse OCL visits them: operation and property calls, variables (a let
     * variable is unbound once its let is left), if and let. A literal operand, or a Boolean of another kind
     * (an iterator, ...), is evaluated on demand instead, which costs as little as recording it, or is as rare.
     */
    private static final class Recorder extends EvaluationVisitorDecorator<Package, Classifier, Operation, Property,
            EnumerationLiteral, Parameter, State, CallOperationAction, SendSignalAction, Constraint, Class, EObject> {
        private static final Object UNSEEN = new Object();
        private final Map<OCLExpression<Classifier>, Integer> slots;
        private final Object[] values;

        Recorder(EvaluationVisitor<Package, Classifier, Operation, Property, EnumerationLiteral, Parameter, State,
                CallOperationAction, SendSignalAction, Constraint, Class, EObject> decorated, Plan plan) {
            super(decorated);
            this.slots = plan.slots;
            this.values = new Object[plan.slots.size()];
            java.util.Arrays.fill(values, UNSEEN);
        }

        private Object record(OCLExpression<Classifier> e, Object value) {
            Integer slot = slots.get(e);
            if (slot != null) {
                values[slot] = value;
            }
            return value;
        }

        /** The node's value; a node Eclipse OCL skipped (short-circuit) is evaluated now, in the same environment. */
        @Nullable Object value(int slot, OCLExpression<Classifier> e) {
            if (values[slot] == UNSEEN) {
                try {
                    values[slot] = visitExpression(e);
                } catch (EvaluationHaltedException halted) {
                    values[slot] = null;
                }
            }
            return values[slot];
        }

        @Override
        public Object visitOperationCallExp(OperationCallExp<Classifier, Operation> e) {
            return record(e, super.visitOperationCallExp(e));
        }

        @Override
        public Object visitPropertyCallExp(PropertyCallExp<Classifier, Property> e) {
            return record(e, super.visitPropertyCallExp(e));
        }

        @Override
        public Object visitVariableExp(VariableExp<Classifier, Parameter> e) {
            return record(e, super.visitVariableExp(e));
        }

        @Override
        public Object visitIfExp(IfExp<Classifier> e) {
            return record(e, super.visitIfExp(e));
        }

        @Override
        public Object visitLetExp(LetExp<Classifier, Parameter> e) {
            return record(e, super.visitLetExp(e));
        }
    }

    /** A Boolean node of the plan: its margin, from the recorded values; null where undefined. */
    private abstract static class Node {
        final int slot;
        final OCLExpression<Classifier> expression;

        Node(int slot, OCLExpression<Classifier> expression) {
            this.slot = slot;
            this.expression = expression;
        }

        final @Nullable Double margin(Recorder r) {
            return r.value(slot, expression) instanceof Boolean verdict ? margin(r, verdict) : null;
        }

        abstract @Nullable Double margin(Recorder r, boolean verdict);
    }

    /** A Boolean without a numeric distance: ±DECIDED by its value. */
    private static final class Decided extends Node {
        Decided(int slot, OCLExpression<Classifier> e) {
            super(slot, e);
        }

        @Override
        Double margin(Recorder r, boolean verdict) {
            return verdict ? DECIDED : -DECIDED;
        }
    }

    /** A numeric comparison: its operands are read from the evaluation; the scale is set once all are planned. */
    private static final class Compare extends Node {
        final int code;
        final int left;
        final int right;
        final OCLExpression<Classifier> leftExpression;
        final OCLExpression<Classifier> rightExpression;
        final List<String> keys;
        double scale = 1.0;

        Compare(int slot, OperationCallExp<Classifier, Operation> e, int left, int right, List<String> keys) {
            super(slot, e);
            this.code = e.getOperationCode();
            this.left = left;
            this.right = right;
            this.leftExpression = e.getSource();
            this.rightExpression = e.getArgument().get(0);
            this.keys = keys;
        }

        @Override
        Double margin(Recorder r, boolean verdict) {
            if (!(r.value(left, leftExpression) instanceof Number a) || !(r.value(right, rightExpression) instanceof Number b)) {
                return verdict ? DECIDED : -DECIDED;
            }
            double x = a.doubleValue();
            double y = b.doubleValue();
            double distance = switch (code) {
                case PredefinedType.LESS_THAN, PredefinedType.LESS_THAN_EQUAL -> y - x;
                case PredefinedType.GREATER_THAN, PredefinedType.GREATER_THAN_EQUAL -> x - y;
                case PredefinedType.EQUAL -> -Math.abs(x - y);
                default -> Math.abs(x - y);
            } / scale;
            if (distance != 0) {
                return distance;
            }
            boolean includesBound = code == PredefinedType.LESS_THAN_EQUAL || code == PredefinedType.GREATER_THAN_EQUAL
                    || code == PredefinedType.EQUAL;
            return includesBound ? ON_BOUND : -ON_BOUND;
        }
    }

    /** and, or, implies, xor, not, if and let over their Boolean operands. */
    private static final class Logic extends Node {
        final int code;
        final List<Node> operands;

        Logic(int slot, OCLExpression<Classifier> e, int code, List<Node> operands) {
            super(slot, e);
            this.code = code;
            this.operands = operands;
        }

        @Override
        @Nullable Double margin(Recorder r, boolean verdict) {
            if (code == PredefinedType.NOT) {
                Double m = operands.get(0).margin(r);
                return m == null ? null : -m;
            }
            if (code == IF) {
                Object condition = r.value(operands.get(0).slot, operands.get(0).expression);
                return condition instanceof Boolean b ? operands.get(b ? 1 : 2).margin(r) : null;
            }
            if (code == LET) {
                return operands.get(0).margin(r);
            }
            Double lhs = operands.get(0).margin(r);
            Double rhs = operands.get(1).margin(r);
            if (code == PredefinedType.XOR) {
                return lhs == null || rhs == null ? null : Math.max(Math.min(lhs, -rhs), Math.min(-lhs, rhs));
            }
            if (code == PredefinedType.IMPLIES) {
                lhs = lhs == null ? null : -lhs;
            }
            // OCL defines "false and invalid" (and the like) by the defined operand; that operand decides the margin.
            if (lhs == null || rhs == null) {
                return lhs == null ? rhs : lhs;
            }
            return code == PredefinedType.AND ? Math.min(lhs, rhs) : Math.max(lhs, rhs);
        }
    }

    private static final int IF = -1;
    private static final int LET = -2;

    /** Builds the plan of one constraint: a node per Boolean, a slot per node whose value the margin reads. */
    private static final class Planner {
        final Map<OCLExpression<Classifier>, Integer> slots = new IdentityHashMap<>();
        final Map<String, double[]> bounds = new LinkedHashMap<>();
        final List<Compare> comparisons = new ArrayList<>();
        private final BiFunction<Classifier, Property, Optional<String>> keyOf;

        Planner(BiFunction<Classifier, Property, Optional<String>> keyOf) {
            this.keyOf = keyOf;
        }

        private int slot(OCLExpression<Classifier> e) {
            return slots.computeIfAbsent(e, k -> slots.size());
        }

        @SuppressWarnings("unchecked")
        Node node(OCLExpression<Classifier> e) {
            int slot = slot(e);
            if (e instanceof OperationCallExp<?, ?> raw) {
                OperationCallExp<Classifier, Operation> call = (OperationCallExp<Classifier, Operation>) raw;
                int code = call.getOperationCode();
                List<OCLExpression<Classifier>> args = call.getArgument();
                switch (code) {
                    case PredefinedType.AND, PredefinedType.OR, PredefinedType.IMPLIES, PredefinedType.XOR -> {
                        return new Logic(slot, e, code, List.of(node(call.getSource()), node(args.get(0))));
                    }
                    case PredefinedType.NOT -> {
                        return new Logic(slot, e, code, List.of(node(call.getSource())));
                    }
                    case PredefinedType.LESS_THAN, PredefinedType.LESS_THAN_EQUAL, PredefinedType.GREATER_THAN,
                            PredefinedType.GREATER_THAN_EQUAL, PredefinedType.EQUAL, PredefinedType.NOT_EQUAL -> {
                        return compare(slot, call);
                    }
                    default -> {
                        return new Decided(slot, e);
                    }
                }
            }
            if (e instanceof IfExp<?> raw) {
                IfExp<Classifier> ifExp = (IfExp<Classifier>) raw;
                return new Logic(slot, e, IF, List.of(new Decided(slot(ifExp.getCondition()), ifExp.getCondition()),
                        node(ifExp.getThenExpression()), node(ifExp.getElseExpression())));
            }
            if (e instanceof LetExp<?, ?> raw) {
                return new Logic(slot, e, LET, List.of(node(((LetExp<Classifier, Parameter>) raw).getIn())));
            }
            return new Decided(slot, e);
        }

        private Compare compare(int slot, OperationCallExp<Classifier, Operation> call) {
            OCLExpression<Classifier> lhs = call.getSource();
            OCLExpression<Classifier> rhs = call.getArgument().get(0);
            List<String> lhsKeys = keys(lhs);
            List<String> rhsKeys = keys(rhs);
            constant(rhs).ifPresent(bound -> lhsKeys.forEach(k -> addBound(k, bound)));
            constant(lhs).ifPresent(bound -> rhsKeys.forEach(k -> addBound(k, bound)));
            List<String> keys = new ArrayList<>(lhsKeys);
            rhsKeys.stream().filter(k -> !keys.contains(k)).forEach(keys::add);
            Compare c = new Compare(slot, call, slot(lhs), slot(rhs), List.copyOf(keys));
            comparisons.add(c);
            return c;
        }

        private void addBound(String key, double bound) {
            bounds.merge(key, new double[] {bound, bound}, Margins::union);
        }

        private List<String> keys(OCLExpression<Classifier> e) {
            List<String> out = new ArrayList<>();
            List<EObject> nodes = new ArrayList<>(List.of(e));
            e.eAllContents().forEachRemaining(nodes::add);
            for (EObject n : nodes) {
                if (n instanceof PropertyCallExp<?, ?> pc && pc.getReferredProperty() instanceof Property p) {
                    Classifier owner = pc.getSource() == null ? null : (Classifier) pc.getSource().getType();
                    keyOf.apply(owner, p).filter(k -> !out.contains(k)).ifPresent(out::add);
                }
            }
            return out;
        }

        /** A literal bound: an Integer or Real literal, or its negation ({@code -30} parses as unary minus). */
        private static Optional<Double> constant(OCLExpression<Classifier> e) {
            if (e instanceof IntegerLiteralExp<?> i && i.getIntegerSymbol() != null) {
                return Optional.of(i.getIntegerSymbol().doubleValue());
            }
            if (e instanceof RealLiteralExp<?> r && r.getRealSymbol() != null) {
                return Optional.of(r.getRealSymbol());
            }
            if (e instanceof OperationCallExp<?, ?> call && call.getOperationCode() == PredefinedType.MINUS
                    && call.getArgument().isEmpty() && call.getSource() != null) {
                @SuppressWarnings("unchecked")
                OCLExpression<Classifier> operand = (OCLExpression<Classifier>) call.getSource();
                return constant(operand).map(v -> -v);
            }
            return Optional.empty();
        }
    }
}
