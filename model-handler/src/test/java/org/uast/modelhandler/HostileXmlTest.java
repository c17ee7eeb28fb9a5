package org.uast.modelhandler;

import static org.junit.jupiter.api.Assertions.assertEquals;
import static org.junit.jupiter.api.Assertions.assertFalse;
import static org.junit.jupiter.api.Assertions.assertThrows;

import java.io.ByteArrayOutputStream;
import java.io.IOException;
import java.io.PrintStream;
import java.net.InetAddress;
import java.net.InetSocketAddress;
import java.nio.charset.StandardCharsets;
import java.nio.file.Files;
import java.nio.file.Path;
import java.util.List;
import java.util.concurrent.atomic.AtomicInteger;

import com.sun.net.httpserver.HttpServer;
import org.junit.jupiter.api.AfterEach;
import org.junit.jupiter.api.BeforeEach;
import org.junit.jupiter.api.Test;
import org.junit.jupiter.api.io.TempDir;

/**
 * A model is a file a user downloads from someone else: no XML parser of the handler may read a DTD, an external
 * entity (a local file, a URL) or expand entities. Each hostile file is written by the test; a local HTTP server
 * counts the requests an http:// reference would make (it must see none).
 */
class HostileXmlTest {
    @TempDir
    Path dir;
    private HttpServer server;
    private final AtomicInteger requests = new AtomicInteger();
    private String doctype;

    @BeforeEach
    void startServer() throws IOException {
        server = HttpServer.create(new InetSocketAddress(InetAddress.getLoopbackAddress(), 0), 0);
        server.createContext("/", exchange -> {
            requests.incrementAndGet();
            byte[] body = "<!ENTITY e \"FETCHED-OVER-HTTP\">".getBytes(StandardCharsets.UTF_8);
            exchange.sendResponseHeaders(200, body.length);
            exchange.getResponseBody().write(body);
            exchange.close();
        });
        server.start();
    }

    @AfterEach
    void stopServer() {
        server.stop(0);
    }

    private String url(String path) {
        return "http://127.0.0.1:" + server.getAddress().getPort() + path;
    }

    /** The mini model with {@code doctype} after the XML declaration and {@code payload} in the Idle state's name. */
    private Path hostile(String doctype, String payload) throws IOException {
        this.doctype = doctype;
        Path model = MiniModel.write(dir, MiniModel.Breakage.NONE);
        String text = Files.readString(model);
        text = text.replaceFirst("\\?>\n", "?>\n" + java.util.regex.Matcher.quoteReplacement(doctype) + "\n")
                .replace(" name=\"Idle\"/>", "><name>Idle" + payload + "</name></subvertex>");
        return Files.writeString(model, text);
    }

    /** The refusal, positioned where the parser is when it meets the declaration: past its name and identifiers. */
    private static String refusal(Path file, String doctype) {
        int column = doctype.replace('[', '>').indexOf('>') + 1;
        return "<" + file + ":2:" + column + ">: DOCTYPE declaration refused: a model needs no DTD, and its entities could"
                + " read local files or URLs [DOCTYPE]";
    }

    /** Loading fails with exactly the refusal; check (text and JSON) print it and nothing of the payload. */
    private void assertRefused(Path model, String... leaks) throws IOException {
        ModelException e = assertThrows(ModelException.class, () -> ModelHandler.open(model, List.of()));
        assertEquals(List.of(refusal(model, doctype)), e.diagnostics().stream().map(Diagnostic::toString).toList());
        Path ocl = Files.writeString(dir.resolve("c.ocl"), "context Drone inv: self.airspeed > 1\n");
        String text = check(model, ocl);
        assertEquals("findings: 1 errors, 0 warnings\nerror   " + refusal(model, doctype) + "\n", text);
        String json = check(model, ocl, "--json");
        var findings = ModelHandler.JSON.readTree(json).get("findings");
        assertEquals(1, findings.size(), json);
        assertEquals(refusal(model, doctype), findings.get(0).get("text").asText());
        for (String leak : leaks) {
            assertFalse(text.contains(leak) || json.contains(leak), leak);
        }
        assertEquals(0, requests.get(), "the parser made an HTTP request");
    }

    private static String check(Path model, Path ocl, String... extra) {
        ByteArrayOutputStream out = new ByteArrayOutputStream();
        List<String> args = new java.util.ArrayList<>(List.of("check", "--model", model.toString(), "--constraints", ocl.toString()));
        args.addAll(List.of(extra));
        assertEquals(1, Cli.run(args.toArray(String[]::new), new PrintStream(out, true, StandardCharsets.UTF_8), System.err));
        return out.toString(StandardCharsets.UTF_8);
    }

    @Test
    void shouldRefuseAnExternalFileEntity() throws IOException {
        assertRefused(hostile("<!DOCTYPE xmi:XMI [<!ENTITY e SYSTEM \"file:///etc/passwd\">]>", "&e;"), "root:");
    }

    @Test
    void shouldRefuseAnExternalDtd() throws IOException {
        Path dtd = Files.writeString(dir.resolve("evil.dtd"), "<!ENTITY e \"FROM-EXTERNAL-DTD\">");
        assertRefused(hostile("<!DOCTYPE xmi:XMI SYSTEM \"" + dtd.toUri() + "\">", "&e;"), "FROM-EXTERNAL-DTD");
        assertRefused(hostile("<!DOCTYPE xmi:XMI SYSTEM \"" + url("/evil.dtd") + "\">", "&e;"), "FETCHED-OVER-HTTP");
    }

    @Test
    void shouldRefuseAParameterEntity() throws IOException {
        Path dtd = Files.writeString(dir.resolve("param.dtd"), "<!ENTITY e \"FROM-PARAMETER-ENTITY\">");
        assertRefused(hostile("<!DOCTYPE xmi:XMI [<!ENTITY % p SYSTEM \"" + dtd.toUri() + "\"> %p;]>", "&e;"),
                "FROM-PARAMETER-ENTITY");
        assertRefused(hostile("<!DOCTYPE xmi:XMI [<!ENTITY % p SYSTEM \"" + url("/param.dtd") + "\"> %p;]>", "&e;"),
                "FETCHED-OVER-HTTP");
    }

    @Test
    void shouldNotFetchAnHttpEntity() throws IOException {
        assertRefused(hostile("<!DOCTYPE xmi:XMI [<!ENTITY e SYSTEM \"" + url("/secret") + "\">]>", "&e;"), "FETCHED-OVER-HTTP");
    }

    @Test
    void shouldRefuseBillionLaughs() throws IOException {
        StringBuilder dtd = new StringBuilder("<!DOCTYPE xmi:XMI [<!ENTITY lol0 \"lol\">");
        for (int i = 1; i <= 9; i++) {
            dtd.append("<!ENTITY lol").append(i).append(" \"").append(("&lol" + (i - 1) + ";").repeat(10)).append("\">");
        }
        assertRefused(hostile(dtd.append("]>").toString(), "&lol9;"), "lollollol");
    }

    @Test
    void shouldRefuseQuadraticBlowUp() throws IOException {
        String dtd = "<!DOCTYPE xmi:XMI [<!ENTITY a \"" + "a".repeat(100_000) + "\">]>";
        assertRefused(hostile(dtd, "&a;".repeat(1_000)), "aaaaaaaaaa");
    }

    @Test
    void shouldRefuseADoctypeInAReferencedProfile() throws IOException {
        Path model = MiniModel.write(dir, MiniModel.Breakage.NONE);
        Path profile = dir.resolve("Mini.profile.uml");
        String declaration = "<!DOCTYPE xmi:XMI [<!ENTITY e SYSTEM \"" + url("/profile") + "\">]>";
        Files.writeString(profile, Files.readString(profile).replaceFirst("\\?>\n", "?>\n" + declaration + "\n"));
        ModelException e = assertThrows(ModelException.class, () -> Loader.load(model));
        assertEquals(refusal(profile, declaration), e.diagnostics().get(0).toString());
        assertEquals(0, requests.get(), "the parser made an HTTP request");
    }
}
