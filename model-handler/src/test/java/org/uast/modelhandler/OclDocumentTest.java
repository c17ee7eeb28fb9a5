package org.uast.modelhandler;

import static org.junit.jupiter.api.Assertions.assertEquals;
import static org.junit.jupiter.api.Assertions.assertThrows;

import java.io.IOException;
import java.nio.file.Files;
import java.nio.file.Path;
import java.util.List;

import org.junit.jupiter.api.Test;
import org.junit.jupiter.api.io.TempDir;

/** Splitting constraint files into invariants, with positions that map back to the file. */
class OclDocumentTest {

    @Test
    void shouldNumberUnnamedInvariantsByPositionAndKeepPositions() {
        List<OclDocument.Invariant> invs = OclDocument.parse("f.ocl", "-- comment with context inv: inside\n"
                + "context A inv: self.x > 0 /* block\n comment */\ncontext A inv named: self.y < 1\n  inv: self.z = 2\n"
                + "C9: context B inv: self.w <> 3\n");
        assertEquals(List.of("C1", "named", "C3", "C9"), invs.stream().map(OclDocument.Invariant::id).toList());
        assertEquals(List.of("A", "A", "A", "B"), invs.stream().map(OclDocument.Invariant::context).toList());
        assertEquals("self.x > 0", invs.get(0).body());
        assertEquals(2, invs.get(0).line());
        assertEquals(16, invs.get(0).column());
        assertEquals(5, invs.get(2).line());
        assertEquals(8, invs.get(2).column());
    }

    @Test
    void shouldReadSeveralFilesInOrderWithIdsUniqueAcrossThem(@TempDir Path dir) throws IOException {
        Path general = Files.writeString(dir.resolve("general.ocl"), "context A inv a: true\ncontext A inv b: true\n");
        Path faults = Files.writeString(dir.resolve("faults.ocl"), "-- faults\ncontext A inv f: false\n");
        List<OclDocument.Invariant> invs = OclDocument.read(List.of(general, faults));
        assertEquals(List.of("a", "b", "f"), invs.stream().map(OclDocument.Invariant::id).toList());
        assertEquals(List.of(general.toString(), general.toString(), faults.toString()),
                invs.stream().map(OclDocument.Invariant::file).toList());
        assertEquals(2, invs.get(2).line());

        Path clash = Files.writeString(dir.resolve("clash.ocl"), "context A inv f: true\n\ncontext A inv b: 1 > 0\n");
        ModelException e = assertThrows(ModelException.class, () -> OclDocument.read(List.of(general, faults, clash)));
        assertEquals(List.of("<" + clash + ":1:18>: duplicate constraint id f, first at <" + faults + ":2:18> [f]",
                "<" + clash + ":3:18>: duplicate constraint id b, first at <" + general + ":2:18> [b]"),
                e.diagnostics().stream().map(Diagnostic::toString).toList());
        ModelException none = assertThrows(ModelException.class, () -> OclDocument.read(List.of()));
        assertEquals("<constraints>: no constraint file given [constraints]", none.getMessage());
    }

    @Test
    void shouldRefuseDuplicateIdsDefinitionsAndStrayText() {
        ModelException dup = assertThrows(ModelException.class,
                () -> OclDocument.parse("f.ocl", "context A inv a: true\ncontext A inv a: false\n"));
        assertEquals("<f.ocl:2:18>: duplicate constraint id a, first at <f.ocl:1:18> [a]", dup.getMessage());
        ModelException def = assertThrows(ModelException.class,
                () -> OclDocument.parse("f.ocl", "context A\ndef: speed : Real = 1.0\n"));
        assertEquals("<f.ocl:2:1>: only invariants are supported, not def [def:]", def.getMessage());
        ModelException stray = assertThrows(ModelException.class, () -> OclDocument.parse("f.ocl", "self.x > 0\n"));
        assertEquals("<f.ocl:1:1>: unexpected text outside an invariant: self.x > 0 [document]", stray.getMessage());
        ModelException empty = assertThrows(ModelException.class, () -> OclDocument.parse("f.ocl", "-- nothing\n"));
        assertEquals("<f.ocl:1:1>: no invariant in the constraint file [f.ocl]", empty.getMessage());
        ModelException blank = assertThrows(ModelException.class, () -> OclDocument.parse("f.ocl", "context A inv e:\n"));
        assertEquals("<f.ocl:1:17>: invariant has no expression [e]", blank.getMessage());
    }
}
