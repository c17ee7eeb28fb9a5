package org.uast.modelhandler;

import java.io.IOException;
import java.io.PrintStream;
import java.io.PrintWriter;
import java.nio.charset.StandardCharsets;
import java.nio.file.Path;
import java.util.ArrayList;
import java.util.List;
import java.util.concurrent.Callable;

import com.fasterxml.jackson.databind.node.ObjectNode;
import org.jspecify.annotations.Nullable;
import picocli.CommandLine;
import picocli.CommandLine.Command;
import picocli.CommandLine.Mixin;
import picocli.CommandLine.Option;

/**
 * {@code java -jar model-handler.jar check|eval-log|serve|bench --model M.uml --constraints C.ocl [...]} (picocli;
 * {@code --help} on the jar or on any command prints its usage). {@code --constraints} may be repeated: the
 * invariants of every file are read in order, ids unique across them. Bad input is reported as
 * {@code <file:line:col>: message [element]} on stderr with exit code 1; a bad command line prints the usage
 * with exit code 2.
 */
@Command(name = "model-handler.jar", mixinStandardHelpOptions = true, version = "model-handler 0.1.0",
        description = "Loads a Papyrus UML model and OCL constraints, flattens the state machine and evaluates the"
                + " constraints with Eclipse OCL.",
        subcommands = {Cli.Check.class, Cli.EvalLogCommand.class, Cli.Serve.class, Cli.BenchCommand.class,
                CommandLine.HelpCommand.class})
public final class Cli implements Runnable {
    @CommandLine.Spec
    CommandLine.Model.CommandSpec spec;
    private PrintStream out = System.out;
    private PrintStream err = System.err;

    @Override
    public void run() {
        throw new CommandLine.ParameterException(spec.commandLine(), "a command is required: check, eval-log, serve or bench");
    }

    public static void main(String[] args) {
        System.exit(run(args, System.out, System.err));
    }

    static int run(String[] args, PrintStream out, PrintStream err) {
        Cli root = new Cli();
        root.out = out;
        root.err = err;
        CommandLine cli = new CommandLine(root);
        cli.setOut(new PrintWriter(out, true, StandardCharsets.UTF_8));
        cli.setErr(new PrintWriter(err, true, StandardCharsets.UTF_8));
        cli.setExecutionExceptionHandler((e, commandLine, parsed) -> {
            PrintWriter w = commandLine.getErr();
            if (e instanceof ModelException m) {
                m.diagnostics().forEach(w::println);
            } else {
                // A bug of ours: said in words, never as an exception class name.
                w.println("internal error of the model handler (please report it): "
                        + (e.getMessage() == null ? "no detail" : e.getMessage()));
            }
            w.flush();
            return 1;
        });
        int code = cli.execute(args);
        out.flush();
        err.flush();
        return code;
    }

    /** The system under test every command reads: model, constraints, and keys mapped by hand. */
    static final class SystemOptions {
        @Option(names = "--model", required = true, paramLabel = "M.uml", description = "the Papyrus UML model")
        Path model;

        @Option(names = "--constraints", required = true, paramLabel = "C.ocl",
                description = "an OCL constraint file; repeat for several (ids unique across them)")
        List<Path> constraints = new ArrayList<>();

        @Option(names = "--map", paramLabel = "KEY=Class.attribute",
                description = "fill Class.attribute with flight-data key KEY, for a model that does not apply the UAS"
                        + " structural profile; repeatable")
        List<String> maps = new ArrayList<>();

        @Option(names = "--mapping", paramLabel = "FILE", description = "a file of KEY=Class.attribute lines (# comments)")
        @Nullable Path mappingFile;

        KeyMapping mapping() {
            return KeyMapping.parse(maps, mappingFile);
        }

        ModelHandler open() {
            return ModelHandler.open(model, constraints, mapping());
        }
    }

    @Command(name = "check", mixinStandardHelpOptions = true,
            description = "Print the model's counts, its flattened machine and every finding; exit 1 on an error.")
    static final class Check implements Callable<Integer> {
        @Mixin
        SystemOptions system;

        @Option(names = "--json", description = "the counts, findings and machine as JSON")
        boolean json;

        @CommandLine.ParentCommand
        Cli cli;

        @Override
        public Integer call() {
            return check(system, json, cli.out);
        }
    }

    @Command(name = "eval-log", mixinStandardHelpOptions = true,
            description = "Evaluate a CSV of samples (a state column, flight-data key columns, an optional time"
                    + " column; RFC 4180) and print, per state, the samples seen and how often each constraint failed"
                    + " or was undefined.")
    static final class EvalLogCommand implements Callable<Integer> {
        @Mixin
        SystemOptions system;

        @Option(names = "--log", required = true, paramLabel = "F.csv", description = "the samples")
        Path log;

        @Option(names = "--json", description = "the per-state table as JSON")
        boolean json;

        @Option(names = "--per-sample", paramLabel = "FILE",
                description = "also write every sample's verdicts and margins to FILE: JSON if it ends in .json, else CSV")
        @Nullable Path perSample;

        @Option(names = "--margins", description = "also print each constraint's smallest margin per state and the"
                + " line that reached it")
        boolean margins;

        @CommandLine.ParentCommand
        Cli cli;

        @Override
        public Integer call() {
            return EvalLog.run(system.open(), log, json, perSample, margins, cli.out, d -> cli.err.println("warning " + d));
        }
    }

    @Command(name = "serve", mixinStandardHelpOptions = true,
            description = "Serve the model over py4j on 127.0.0.1 (a free port; the token is read from UAST_GATEWAY_TOKEN),"
                    + " print 'UAST-GATEWAY READY port=N', exit on stdin EOF or when the parent exits.")
    static final class Serve implements Callable<Integer> {
        @Mixin
        SystemOptions system;

        @CommandLine.ParentCommand
        Cli cli;

        @Override
        public Integer call() throws IOException {
            ModelHandler handler = system.open();
            handler.model().unmappedAttributes().forEach(d -> cli.err.println("warning " + d));
            return Gateway.serve(handler, System.in);
        }
    }

    @Command(name = "bench", mixinStandardHelpOptions = true, description = "Evaluation throughput inside the JVM (for bench/ocl_eval.py).")
    static final class BenchCommand implements Callable<Integer> {
        @Mixin
        SystemOptions system;

        @Option(names = "--samples", defaultValue = "20000", description = "samples to evaluate (default ${DEFAULT-VALUE})")
        int samples;

        @Option(names = "--rebuild", description = "also time rebuilding the instance model per sample")
        boolean rebuild;

        @Option(names = "--margins", description = "time verdicts with margins and verdicts alone, sample by sample")
        boolean margins;

        @Option(names = "--seed", defaultValue = "1", description = "seed of the random samples (default ${DEFAULT-VALUE})")
        long seed;

        @CommandLine.ParentCommand
        Cli cli;

        @Override
        public Integer call() {
            return Bench.run(system.open(), system.constraints, samples, rebuild, margins, seed, cli.out);
        }
    }

    static int check(SystemOptions system, boolean json, PrintStream out) {
        ModelHandler handler = null;
        List<Diagnostic> findings;
        try {
            handler = system.open();
            findings = handler.lint();
        } catch (ModelException e) {
            findings = e.diagnostics();
        }
        boolean failed = findings.stream().anyMatch(Diagnostic::isError);
        if (json) {
            ObjectNode root = ModelHandler.checkJson(handler, findings);
            if (handler != null) {
                root.set("machine", readTree(handler.describe()));
            }
            out.println(root.toPrettyString());
            return failed ? 1 : 0;
        }
        if (handler != null) {
            out.println("model " + system.model);
            ModelHandler.counts(handler).forEach((k, v) -> out.println(String.format("  %-22s %d", k, v)));
            ModelHandler.constraintsPerFile(handler).forEach((f, n) -> out.println(String.format("    %4d in %s", n, f)));
            out.println("flattened machine (initial " + handler.flat().initial() + "):");
            for (var e : handler.flat().bySource().entrySet()) {
                FlatMachine.FlatState s = handler.flat().state(e.getKey()).orElseThrow();
                out.println("  " + s.name() + (s.initial() ? " [initial]" : "") + (s.isFinal() ? " [final]" : ""));
                for (FlatMachine.FlatTransition t : e.getValue()) {
                    out.println("    --" + t.event() + "--> " + t.target() + (t.guard() == null ? "" : " [" + t.guard() + "]"));
                }
            }
        }
        out.println("findings: " + findings.stream().filter(Diagnostic::isError).count() + " errors, "
                + findings.stream().filter(d -> !d.isError()).count() + " warnings");
        findings.forEach(d -> out.println((d.isError() ? "error   " : "warning ") + d));
        return failed ? 1 : 0;
    }

    private static com.fasterxml.jackson.databind.JsonNode readTree(String json) {
        try {
            return ModelHandler.JSON.readTree(json);
        } catch (IOException e) {
            throw new IllegalStateException("describe() wrote unreadable JSON: " + e.getMessage(), e);
        }
    }
}
