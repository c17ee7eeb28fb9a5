package org.uast.modelhandler;

import static org.junit.jupiter.api.Assertions.assertEquals;

import java.io.IOException;
import java.nio.file.Files;
import java.nio.file.Path;
import java.util.List;

import org.junit.jupiter.api.Test;
import org.junit.jupiter.api.io.TempDir;

/** Linter rules found on the parsed constraint: 'S and A or B', and a constraint undefined for every value. */
class LinterRulesTest {
    @TempDir
    Path dir;

    @Test
    void shouldFlagStateAndThenOrAndConstraintsThatAreNeverDefined() throws IOException {
        Path model = MiniModel.write(dir, MiniModel.Breakage.NONE);
        Path ocl = Files.writeString(dir.resolve("rules.ocl"), "context Drone\n"
                + "inv andOr: self.oclIsInState(Fast) and self.airspeed > 10 or self.airspeed < 2\n"
                + "inv parenthesised: self.oclIsInState(Fast) and (self.airspeed > 10 or self.airspeed < 2)\n"
                + "inv implied: self.oclIsInState(Fast) implies self.airspeed > 10 or self.airspeed < 2\n"
                + "inv division: self.airspeed / 0 > 1\n"
                + "inv defined: self.airspeed / 2 > -1\n");
        List<String> findings = ModelHandler.open(model, List.of(ocl)).lint().stream()
                .filter(d -> d.file().equals(ocl.toString())).map(Diagnostic::toString).toList();
        assertEquals(List.of(
                "<" + ocl + ":2:12>: 'S and A or B' reads as '(S and A) or B': OCL binds 'and' tighter than 'or', so read"
                        + " literally B alone satisfies it in every state, not only in [Fast]; write 'S implies (A or B)' [andOr]",
                "<" + ocl + ":3:20>: state invariant written with 'and': read literally it fails in every state but [Fast]; it"
                        + " is applied only there (write 'implies') [parenthesised]",
                "<" + ocl + ":5:15>: undefined for every value of its keys [UAV.airspeed] (probed -1000 to 1000 in Idle): it"
                        + " can never pass or fail (a division by zero, an attribute no key fills?) [division]"),
                findings);
    }
}
