package org.uast.modelhandler;

import java.nio.file.Path;
import java.util.ArrayList;
import java.util.LinkedHashMap;
import java.util.List;
import java.util.Map;

import com.fasterxml.jackson.core.JsonProcessingException;
import com.fasterxml.jackson.databind.JsonNode;
import com.fasterxml.jackson.databind.ObjectMapper;
import com.fasterxml.jackson.databind.node.ArrayNode;
import com.fasterxml.jackson.databind.node.ObjectNode;
import org.jspecify.annotations.Nullable;

/**
 * The model handler's facade: one system under test (model + constraints) loaded, flattened, instantiated and
 * compiled, with JSON in and out for the gateway and the CLI.
 *
 * <pre>{@code
 * ModelHandler h = ModelHandler.open(Path.of("ArduCopter.uml"), List.of(Path.of("ArduCopter.ocl")));
 * String result = h.evaluate("TakeOff", "{\"UAV.thrust\": 0.5}");   // {"failed":[...],"undefined":[...],"micros":..,"margins":{..}}
 * }</pre>
 *
 * Not thread-safe: the instance model is filled in place, so the gateway runs one call at a time.
 */
public final class ModelHandler {
    /** Larger requests than this are refused before parsing (a sample is a few hundred bytes). */
    public static final int MAX_REQUEST_CHARS = 8 * 1024 * 1024;
    /** NaN and Infinity are read as numbers so that the sample check can name the key that carries them. */
    static final ObjectMapper JSON = com.fasterxml.jackson.databind.json.JsonMapper.builder()
            .enable(com.fasterxml.jackson.core.json.JsonReadFeature.ALLOW_NON_NUMERIC_NUMBERS).build();

    private final DomainModel model;
    private final FlatMachine flat;
    private final InstanceModel instances;
    private final ConstraintEvaluator evaluator;

    private ModelHandler(DomainModel model, FlatMachine flat, InstanceModel instances, ConstraintEvaluator evaluator) {
        this.model = model;
        this.flat = flat;
        this.instances = instances;
        this.evaluator = evaluator;
    }

    /**
     * Loads a model and its constraint files (their invariants in order, ids unique across them); every problem
     * that makes them unusable is thrown at once.
     */
    public static ModelHandler open(Path modelFile, List<Path> constraintsFiles) {
        return open(modelFile, constraintsFiles, KeyMapping.NONE);
    }

    /** As {@link #open(Path, List)}, with flight-data keys mapped by hand onto a model without our profile. */
    public static ModelHandler open(Path modelFile, List<Path> constraintsFiles, KeyMapping mapping) {
        DomainModel model = Loader.load(modelFile).withMapping(mapping);
        FlatMachine flat = Flattener.flatten(model);
        InstanceModel instances = new InstanceModel(model);
        ConstraintEvaluator evaluator = new ConstraintEvaluator(model, flat, instances, constraintsFiles);
        return new ModelHandler(model, flat, instances, evaluator);
    }

    public DomainModel model() {
        return model;
    }

    public FlatMachine flat() {
        return flat;
    }

    public ConstraintEvaluator evaluator() {
        return evaluator;
    }

    public InstanceModel instances() {
        return instances;
    }

    public List<Diagnostic> lint() {
        return Linter.lint(model, flat, evaluator);
    }

    // ---- JSON API (Contract 2) --------------------------------------------------------------------------------

    public String describe() {
        ObjectNode root = JSON.createObjectNode();
        root.put("model", model.root().getName());
        root.put("model_file", model.modelFile());
        evaluator.constraintsFiles().forEach(root.putArray("constraints_files")::add);
        ArrayNode classes = root.putArray("classes");
        for (DomainModel.DomainClass c : model.classes()) {
            ObjectNode n = classes.addObject();
            n.put("name", c.name());
            ArrayNode stereotypes = n.putArray("stereotypes");
            c.stereotypes().forEach(s -> stereotypes.add(s.getName()));
            ObjectNode tagged = n.putObject("tagged_values");
            c.taggedValues().forEach(tagged::put);
        }
        ArrayNode states = root.putArray("states");
        for (FlatMachine.FlatState s : flat.states()) {
            ObjectNode n = states.addObject();
            n.put("name", s.name());
            s.path().forEach(n.putArray("path")::add);
            s.stereotypes().forEach(n.putArray("stereotypes")::add);
            n.put("initial", s.initial());
            n.put("final", s.isFinal());
        }
        ArrayNode events = root.putArray("events");
        for (DomainModel.EventInfo e : model.events()) {
            ObjectNode n = events.addObject();
            n.put("name", e.name());
            e.stereotypes().forEach(n.putArray("stereotypes")::add);
            n.put("operation", e.operation());
        }
        ArrayNode transitions = root.putArray("transitions");
        for (FlatMachine.FlatTransition t : flat.transitions()) {
            ObjectNode n = transitions.addObject();
            n.put("source", t.source());
            n.put("event", t.event());
            n.put("target", t.target());
            n.put("guard", t.guard());
        }
        ArrayNode observations = root.putArray("observations");
        for (DomainModel.Observation o : model.observations()) {
            ObjectNode n = observations.addObject();
            n.put("key", o.key());
            n.put("class", o.owner().name());
            n.put("property", o.property().getName());
            n.put("type", o.type());
        }
        ArrayNode constraints = root.putArray("constraints");
        for (ConstraintEvaluator.Compiled c : evaluator.constraints()) {
            ObjectNode n = constraints.addObject();
            n.put("id", c.id());
            n.put("file", c.file());
            c.states().stream().sorted(java.util.Comparator.comparingInt(this::stateIndex)).forEach(n.putArray("states")::add);
            n.put("text", c.text());
            c.keys().forEach(n.putArray("keys")::add);
        }
        return root.toString();
    }

    private int stateIndex(String name) {
        for (int i = 0; i < flat.states().size(); i++) {
            if (flat.states().get(i).name().equals(name)) {
                return i;
            }
        }
        return Integer.MAX_VALUE;
    }

    public String evaluate(String state, String sampleJson) {
        return resultNode(evaluator.evaluateMargins(given(state, "state"), sample(sampleJson, "sample"))).toString();
    }

    /** A request argument that must be given (py4j passes Python's None as null). */
    private static String given(@Nullable String value, String what) {
        if (value == null) {
            throw new ModelException(Diagnostic.error("request", 0, 0, "no " + what + " given (null)", what));
        }
        return value;
    }

    public String evaluateBatch(String state, String samplesJson) {
        JsonNode array = parse(samplesJson, "samples");
        if (!array.isArray()) {
            throw new ModelException(Diagnostic.error("samples", 1, 1, "expected a JSON array of samples", "samples"));
        }
        ArrayNode out = JSON.createArrayNode();
        int i = 0;
        for (JsonNode node : array) {
            String where = "samples[" + i++ + "]";
            out.add(resultNode(evaluator.evaluateMargins(given(state, "state"), sample(node, where))));
        }
        return out.toString();
    }

    public @Nullable String resolve(String state, String event, String sampleJson) {
        return evaluator.resolve(given(state, "state"), given(event, "event"), sample(sampleJson, "sample"));
    }

    public void saveInstanceModel(String path) {
        instances.save(Path.of(given(path, "path")));
    }

    public String check() {
        return checkJson(this, lint()).toString();
    }

    static ObjectNode checkJson(@Nullable ModelHandler h, List<Diagnostic> findings) {
        ObjectNode root = JSON.createObjectNode();
        if (h != null) {
            ObjectNode counts = root.putObject("counts");
            counts(h).forEach(counts::put);
            ObjectNode perFile = root.putObject("constraints_per_file");
            constraintsPerFile(h).forEach(perFile::put);
        }
        ArrayNode list = root.putArray("findings");
        for (Diagnostic d : findings) {
            ObjectNode n = list.addObject();
            n.put("severity", d.severity().name().toLowerCase(java.util.Locale.ROOT));
            n.put("file", d.file());
            // An unknown position is null, never 0.
            n.put("line", d.line() > 0 ? d.line() : null);
            n.put("column", d.column() > 0 ? d.column() : null);
            n.put("message", d.message());
            n.put("element", d.element());
            n.put("text", d.toString());
        }
        root.put("errors", findings.stream().filter(Diagnostic::isError).count());
        root.put("warnings", findings.stream().filter(d -> !d.isError()).count());
        return root;
    }

    /**
     * What the paper's "Modeling statistics" count, each named for what it is: classes; properties (the classes'
     * attributes, those their stereotypes give included) apart from association ends; UML states (final states
     * included) and those carrying a stereotype; events; UML transitions; the flattened machine; constraints.
     */
    static Map<String, Integer> counts(ModelHandler h) {
        Map<String, Integer> out = new LinkedHashMap<>();
        out.put("classes", h.model.classes().size());
        out.put("properties", h.model.classes().stream()
                .mapToInt(c -> c.ownedProperties().size() + c.stereotypeProperties().size()).sum());
        out.put("association_ends", h.model.classes().stream().mapToInt(c -> c.associationEnds().size()).sum());
        int states = 0;
        int stereotypedStates = 0;
        int transitions = 0;
        for (var it = h.model.root().eAllContents(); it.hasNext();) {
            Object o = it.next();
            if (o instanceof org.eclipse.uml2.uml.State s) {
                states++;
                if (!s.getAppliedStereotypes().isEmpty()) {
                    stereotypedStates++;
                }
            } else if (o instanceof org.eclipse.uml2.uml.Transition) {
                transitions++;
            }
        }
        out.put("states", states);
        out.put("stereotyped_states", stereotypedStates);
        out.put("flattened_states", h.flat.states().size());
        out.put("events", h.model.events().size());
        out.put("transitions", transitions);
        out.put("flattened_transitions", h.flat.transitions().size());
        out.put("constraints", h.evaluator.constraints().size());
        return out;
    }

    /** Constraints read from each file, in the order the files were given. */
    static Map<String, Integer> constraintsPerFile(ModelHandler h) {
        Map<String, Integer> out = new LinkedHashMap<>();
        h.evaluator.constraintsFiles().forEach(f -> out.put(f, 0));
        h.evaluator.constraints().forEach(c -> out.merge(c.file(), 1, Integer::sum));
        return out;
    }

    static ObjectNode resultNode(ConstraintEvaluator.Result r) {
        ObjectNode n = JSON.createObjectNode();
        r.failed().forEach(n.putArray("failed")::add);
        r.undefined().forEach(n.putArray("undefined")::add);
        n.put("micros", r.micros());
        return n;
    }

    /** The verdicts, then {@code "margins"}: each applicable constraint's signed margin, null where undefined. */
    static ObjectNode resultNode(ConstraintEvaluator.MarginResult r) {
        ObjectNode n = resultNode(r.verdicts());
        ObjectNode margins = n.putObject("margins");
        r.margins().forEach(margins::put);
        return n;
    }

    private static JsonNode parse(String json, String where) {
        if (json == null) {
            throw new ModelException(Diagnostic.error(where, 0, 0, "missing JSON", where));
        }
        if (json.length() > MAX_REQUEST_CHARS) {
            throw new ModelException(Diagnostic.error(where, 0, 0, "oversized request: " + json.length()
                    + " characters, at most " + MAX_REQUEST_CHARS, where));
        }
        try {
            return JSON.readTree(json);
        } catch (JsonProcessingException e) {
            var loc = e.getLocation();
            throw new ModelException(Diagnostic.error(where, loc == null ? 0 : loc.getLineNr(), loc == null ? 0 : loc.getColumnNr(),
                    "malformed JSON: " + e.getOriginalMessage(), where));
        }
    }

    static Map<String, Double> sample(String json, String where) {
        return sample(parse(json, where), where);
    }

    /** A sample: a JSON object of finite numbers; anything else is refused, naming the key. */
    static Map<String, Double> sample(JsonNode node, String where) {
        if (!node.isObject()) {
            throw new ModelException(Diagnostic.error(where, 1, 1, "expected a JSON object of flight-data keys to numbers", where));
        }
        if (node.size() > InstanceModel.MAX_SAMPLE_KEYS) {
            throw new ModelException(Diagnostic.error(where, 0, 0, "oversized sample: " + node.size() + " keys, at most "
                    + InstanceModel.MAX_SAMPLE_KEYS, where));
        }
        Map<String, Double> out = new java.util.HashMap<>();
        List<Diagnostic> problems = new ArrayList<>();
        var it = node.fields();
        while (it.hasNext()) {
            var e = it.next();
            JsonNode v = e.getValue();
            if (v.isNumber()) {
                out.put(e.getKey(), v.doubleValue());
            } else {
                problems.add(Diagnostic.error(where, 0, 0, "sample value is not a number: " + v, e.getKey()));
            }
        }
        if (!problems.isEmpty()) {
            throw new ModelException(problems);
        }
        InstanceModel.validate(out, where);
        return out;
    }
}
