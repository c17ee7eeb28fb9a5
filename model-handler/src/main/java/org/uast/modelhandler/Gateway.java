package org.uast.modelhandler;

import java.io.IOException;
import java.io.InputStream;
import java.net.InetAddress;
import java.util.function.Supplier;

import org.jspecify.annotations.Nullable;

import py4j.GatewayServer;

/**
 * The py4j entry point (Contract 2): every method takes and returns JSON strings, and calls run one at a time,
 * because the instance model is filled in place. A call runs on the py4j thread that received it, under one lock:
 * handing it to a model thread instead costs two more thread wake-ups per call, which on a loaded machine cost
 * more than the evaluation. Bad input comes back as a {@link ModelException} whose message names file, line and
 * element; the gateway stays up for the next call.
 */
public final class Gateway {
    /** The line the Python client waits for; the port follows. */
    public static final String READY = "UAST-GATEWAY READY port=";
    /** The environment variable holding the auth token. */
    public static final String TOKEN_ENV = "UAST_GATEWAY_TOKEN";

    private final ModelHandler handler;
    private final Object modelLock = new Object();

    public Gateway(ModelHandler handler) {
        this.handler = handler;
    }

    public String describe() {
        return oneAtATime(handler::describe);
    }

    public String evaluate(String state, String sampleJson) {
        return oneAtATime(() -> handler.evaluate(state, sampleJson));
    }

    public String evaluateBatch(String state, String samplesJson) {
        return oneAtATime(() -> handler.evaluateBatch(state, samplesJson));
    }

    public @Nullable String resolve(String state, String event, String sampleJson) {
        return oneAtATime(() -> handler.resolve(state, event, sampleJson));
    }

    public String saveInstanceModel(String path) {
        return oneAtATime(() -> {
            handler.saveInstanceModel(path);
            return path;
        });
    }

    public String check() {
        return oneAtATime(handler::check);
    }

    private <T extends @Nullable Object> T oneAtATime(Supplier<T> call) {
        synchronized (modelLock) {
            try {
                return call.get();
            } catch (ModelException e) {
                throw e;
            } catch (RuntimeException e) {
                // A bug of ours: said in words (no exception class name), with the detail the exception carries.
                throw new IllegalStateException("internal error of the model handler (please report it): "
                        + (e.getMessage() == null ? "no detail" : e.getMessage()), e);
            }
        }
    }

    /**
     * Serves until the parent dies: listens on 127.0.0.1 only, on a free port, requires the token from
     * {@code UAST_GATEWAY_TOKEN}, prints one ready line, and exits on stdin EOF or when the parent process exits.
     */
    static int serve(ModelHandler handler, InputStream parentLink) throws IOException {
        String token = System.getenv(TOKEN_ENV);
        if (token == null || token.isBlank()) {
            System.err.println("serve: set " + TOKEN_ENV + " to the auth token clients must present");
            return 2;
        }
        GatewayServer server = new GatewayServer.GatewayServerBuilder()
                .entryPoint(new Gateway(handler))
                .javaAddress(InetAddress.getLoopbackAddress())
                .javaPort(0)
                .authToken(token)
                .build();
        server.start(true);
        ProcessHandle.current().parent().ifPresent(p -> p.onExit().thenRun(() -> shutdown(server, "parent exited")));
        System.out.println(READY + server.getListeningPort());
        System.out.flush();
        byte[] buffer = new byte[256];
        while (parentLink.read(buffer) >= 0) {
            // Nothing is expected on stdin; its EOF means the parent is gone.
        }
        shutdown(server, "stdin closed");
        return 0;
    }

    private static void shutdown(GatewayServer server, String why) {
        System.err.println("UAST-GATEWAY stopping: " + why);
        server.shutdown();
        System.exit(0);
    }
}
