package org.uast.modelhandler;

import static org.junit.jupiter.api.Assertions.assertEquals;
import static org.junit.jupiter.api.Assertions.assertFalse;
import static org.junit.jupiter.api.Assertions.assertTrue;

import java.nio.file.Path;
import java.util.ArrayList;
import java.util.HashMap;
import java.util.List;
import java.util.Map;
import java.util.stream.Stream;

import org.junit.jupiter.api.Test;
import org.junit.jupiter.params.ParameterizedTest;
import org.junit.jupiter.params.provider.Arguments;
import org.junit.jupiter.params.provider.CsvSource;
import org.junit.jupiter.params.provider.MethodSource;

/**
 * The project's own constraints (shared-models/ArduCopter/ArduCopter.ocl, whose bounds differ from the published
 * file's, and the fault checks F01-F03 of ArduCopter-faults.ocl), each just inside and just outside each of its
 * bounds, with real and integer steps, in a state where it applies and in one where it does not. The table is
 * written from the constraint files by hand, independently of the evaluator's own analysis: a bound changed in
 * a file must be changed here too.
 */
class ProjectTruthTableTest {
    private static final Path DIR = Published.repo().resolve("shared-models/ArduCopter");

    /** id, key, lower bound (inclusive), upper bound (inclusive), a state it applies in (null: all), one it does not. */
    record Row(String id, String key, Double lo, Double hi, String state, String elsewhere) {
        @Override
        public String toString() {
            return id;
        }
    }

    private static final String ALL = null;

    static final List<Row> TABLE = List.of(
            new Row("C01_airspeed_range", "UAV.airspeed", 0.0, 25.0, ALL, null),
            new Row("C02_groundspeed_range", "UAV.groundspeed", 0.0, 20.0, ALL, null),
            new Row("C03_thrust_range", "UAV.thrust", 0.0, 1.0, ALL, null),
            new Row("C04_heading_range", "UAV.heading", 0.0, 360.0, ALL, null),
            new Row("C05_position_valid", "Location.latitude", -90.0, 90.0, ALL, null),
            new Row("C05_position_valid", "Location.longitude", -180.0, 180.0, ALL, null),
            new Row("C06_altitude_range", "LocationGlobalRelative.altitude_AGL", -1.0, 1000.0, ALL, null),
            new Row("C08_roll_range", "Attitude.roll", -35.0, 35.0, ALL, null),
            new Row("C09_pitch_range", "Attitude.pitch", -35.0, 35.0, ALL, null),
            new Row("C10_yaw_range", "Attitude.yaw", -180.0, 180.0, ALL, null),
            new Row("C11_roll_speed_range", "Attitude.roll_speed", -180.0, 180.0, ALL, null),
            new Row("C12_pitch_speed_range", "Attitude.pitch_speed", -180.0, 180.0, ALL, null),
            new Row("C13_yaw_speed_range", "Attitude.yaw_speed", -210.0, 210.0, ALL, null),
            new Row("C14_yaw_rate_range", "Attitude.yaw_rate", -210.0, 210.0, ALL, null),
            new Row("C16_takeoff_airspeed", "UAV.airspeed", 0.0, 5.0, "TakeOff", "Landing"),
            new Row("C17_takeoff_groundspeed", "UAV.groundspeed", 0.0, 3.0, "TakeOff", "Landing"),
            new Row("C18_takeoff_altitude", "LocationGlobalRelative.altitude_AGL", -1.0, 12.0, "TakeOff", "Landing"),
            new Row("C19_landing_airspeed", "UAV.airspeed", 0.0, 12.0, "Landing", "TakeOff"),
            new Row("C20_landing_groundspeed", "UAV.groundspeed", 0.0, 12.0, "Landing", "TakeOff"),
            new Row("C21_landing_altitude", "LocationGlobalRelative.altitude_AGL", -1.0, 100.0, "Landing", "Armed"),
            new Row("C22_climb_airspeed", "UAV.airspeed", 0.0, 15.0, "Climb_FlyingStraight", "Landing"),
            new Row("C23_climb_groundspeed", "UAV.groundspeed", 0.0, 12.0, "Climb_TurningLeft", "Landing"),
            new Row("C24_climb_altitude", "LocationGlobalRelative.altitude_AGL", -1.0, 100.0, "Climb_TurningRight",
                    "Descent_TurningRight"),
            new Row("C25_descent_airspeed", "UAV.airspeed", 0.0, 15.0, "Descent_FlyingStraight", "Landing"),
            new Row("C26_descent_groundspeed", "UAV.groundspeed", 0.0, 12.0, "Descent_TurningLeft", "Landing"),
            new Row("C27_descent_altitude", "LocationGlobalRelative.altitude_AGL", -1.0, 100.0, "Descent_TurningRight",
                    "Climb_TurningRight"),
            new Row("C28_poshold_airspeed", "UAV.airspeed", 0.0, 15.0, "PositionHold", "Landing"),
            new Row("C29_poshold_groundspeed", "UAV.groundspeed", 0.0, 12.0, "PositionHold", "Landing"),
            new Row("C30_poshold_altitude", "LocationGlobalRelative.altitude_AGL", -1.0, 100.0, "PositionHold", "Armed"),
            new Row("C31_poshold_roll", "Attitude.roll", -10.0, 10.0, "PositionHold", "Loitering_FlyingStraight"),
            new Row("C32_poshold_pitch", "Attitude.pitch", -35.0, 35.0, "PositionHold", "Armed"),
            new Row("C33_poshold_yaw", "Attitude.yaw", -180.0, 180.0, "PositionHold", "Armed"),
            new Row("C34_althold_airspeed", "UAV.airspeed", 0.0, 15.0, "AltitudeHold_FlyingStraight", "Landing"),
            new Row("C35_althold_groundspeed", "UAV.groundspeed", 0.0, 12.0, "AltitudeHold_TurningLeft", "Landing"),
            new Row("C36_althold_altitude", "LocationGlobalRelative.altitude_AGL", -1.0, 100.0,
                    "AltitudeHold_TurningRight", "Armed"),
            new Row("C37_loiter_airspeed", "UAV.airspeed", 0.0, 15.0, "Loitering_FlyingStraight", "Landing"),
            new Row("C38_loiter_groundspeed", "UAV.groundspeed", 0.0, 12.5, "Loitering_TurningLeft", "Landing"),
            new Row("C39_loiter_altitude", "LocationGlobalRelative.altitude_AGL", -1.0, 100.0, "Loitering_TurningRight",
                    "Armed"),
            new Row("C40_straight_roll", "Attitude.roll", -35.0, 35.0, "Climb_FlyingStraight", "Climb_TurningLeft"),
            new Row("C41_straight_pitch", "Attitude.pitch", -35.0, 35.0, "Descent_FlyingStraight", "Descent_TurningLeft"),
            new Row("C42_straight_yaw", "Attitude.yaw", -180.0, 180.0, "Loitering_FlyingStraight", "Loitering_TurningLeft"),
            new Row("C43_right_roll", "Attitude.roll", -35.0, 35.0, "Climb_TurningRight", "Climb_TurningLeft"),
            new Row("C44_right_pitch", "Attitude.pitch", -35.0, 35.0, "AltitudeHold_TurningRight",
                    "AltitudeHold_FlyingStraight"),
            new Row("C45_right_yaw", "Attitude.yaw", -180.0, 180.0, "Descent_TurningRight", "Descent_TurningLeft"),
            new Row("C46_left_roll", "Attitude.roll", -35.0, 35.0, "Climb_TurningLeft", "Climb_TurningRight"),
            new Row("C47_left_pitch", "Attitude.pitch", -35.0, 35.0, "Loitering_TurningLeft", "Loitering_FlyingStraight"),
            new Row("C48_left_yaw", "Attitude.yaw", -180.0, 180.0, "AltitudeHold_TurningLeft", "AltitudeHold_TurningRight"),
            // Loitering while not turning; the turns are bounded by C14 instead.
            new Row("F01_loiter_yaw_rate", "Attitude.yaw_rate", -40.0, 40.0, "Loitering_FlyingStraight",
                    "Loitering_TurningLeft"),
            // at the nominal 5 m: 5 * 0.95 - 1 .. 5 * 1.22 + 1
            new Row("F02_rangefinder_altitude", "RangeFinder.distance", 3.75, 7.1, ALL, null),
            // at the nominal 80 % charge
            new Row("F03_battery_voltage", "Battery.voltage", 10.5, null, ALL, null));

    private static ModelHandler handler;

    static synchronized ConstraintEvaluator evaluator() {
        if (handler == null) {
            handler = ModelHandler.open(DIR.resolve("ArduCopter.uml"),
                    List.of(DIR.resolve("ArduCopter.ocl"), DIR.resolve("ArduCopter-faults.ocl")));
        }
        return handler.evaluator();
    }

    /** Inside every bound of the 51 constraints in every state. */
    static Map<String, Double> nominal() {
        Map<String, Double> s = new HashMap<>();
        s.put("UAV.airspeed", 2.0);
        s.put("UAV.groundspeed", 2.0);
        s.put("UAV.thrust", 0.5);
        s.put("UAV.heading", 50.0);
        s.put("Location.latitude", 45.0);
        s.put("Location.longitude", 7.6);
        s.put("LocationGlobalRelative.altitude_AGL", 5.0);
        s.put("Battery.level", 80.0);
        s.put("Battery.voltage", 12.0);
        s.put("Attitude.roll", 2.0);
        s.put("Attitude.pitch", 2.0);
        s.put("Attitude.yaw", 2.0);
        s.put("Attitude.roll_speed", 2.0);
        s.put("Attitude.pitch_speed", 2.0);
        s.put("Attitude.yaw_speed", 2.0);
        s.put("Attitude.yaw_rate", 2.0);
        s.put("RangeFinder.distance", 5.0);
        s.put("Velocity.vz", 0.0);
        return s;
    }

    /** Just inside / just outside each bound: by 0.001 for reals, by 1 for integers (every bound is inclusive). */
    static Stream<Arguments> cases() {
        List<Arguments> out = new ArrayList<>();
        for (Row r : TABLE) {
            for (double step : new double[] {0.001, 1.0}) {
                String kind = step < 1 ? "real" : "integer";
                if (r.lo() != null) {
                    out.add(Arguments.of(r, kind + " lower inside", r.lo(), false));
                    out.add(Arguments.of(r, kind + " lower outside", r.lo() - step, true));
                }
                if (r.hi() != null) {
                    out.add(Arguments.of(r, kind + " upper inside", r.hi(), false));
                    out.add(Arguments.of(r, kind + " upper outside", r.hi() + step, true));
                }
            }
        }
        return out.stream();
    }

    @Test
    void shouldViolateNothingAtTheNominalSampleInAnyState() {
        for (String state : List.of("Disarmed", "Armed", "TakeOff", "Climb_FlyingStraight", "Climb_TurningLeft",
                "Loitering_FlyingStraight", "Loitering_TurningRight", "PositionHold", "AltitudeHold_TurningLeft",
                "Descent_TurningRight", "Landing", "Landed")) {
            ConstraintEvaluator.Result r = evaluator().evaluate(state, nominal());
            assertEquals(List.of(), r.failed(), state);
            assertEquals(List.of(), r.undefined(), state);
        }
    }

    @ParameterizedTest(name = "{0} {1} {2} -> violated={3}")
    @MethodSource("cases")
    void shouldFailExactlyOutsideTheBoundsInItsState(Row row, String variant, double value, boolean violated) {
        Map<String, Double> s = nominal();
        s.put(row.key(), value);
        String state = row.state() == null ? "Climb_TurningLeft" : row.state();
        ConstraintEvaluator.Result r = evaluator().evaluate(state, s);
        assertEquals(violated, r.failed().contains(row.id()), () -> row.id() + " " + variant + " in " + state + ": " + r);
        assertFalse(r.undefined().contains(row.id()), () -> row.id() + " undefined: " + r);
        if (row.state() == null) {
            assertEquals(violated, evaluator().evaluate("Disarmed", s).failed().contains(row.id()));
        }
    }

    @ParameterizedTest(name = "{0} is not evaluated outside its state")
    @MethodSource("stateRows")
    void shouldNotApplyOutsideItsState(Row row) {
        Map<String, Double> s = nominal();
        s.put(row.key(), row.hi() + 1);
        ConstraintEvaluator.Result out = evaluator().evaluate(row.elsewhere(), s);
        assertFalse(out.failed().contains(row.id()) || out.undefined().contains(row.id()), out::toString);
        assertTrue(evaluator().evaluate(row.state(), s).failed().contains(row.id()));
    }

    static Stream<Row> stateRows() {
        return TABLE.stream().filter(r -> r.state() != null);
    }

    @Test
    void shouldAskForAPositionFixNotJustAnglesInRange() {
        Map<String, Double> s = nominal();
        s.put("Location.latitude", 0.0);
        assertFalse(evaluator().evaluate("Armed", s).failed().contains("C05_position_valid"));
        s.put("Location.longitude", 0.0);
        assertEquals(List.of("C05_position_valid"), evaluator().evaluate("Armed", s).failed());
    }

    @Test
    void shouldBoundTheBatteryLevelAboveTenPercentInEveryStateAndWhenArmed() {
        Map<String, Double> s = nominal();
        s.put("Battery.level", 10.001);
        assertEquals(List.of(), evaluator().evaluate("Armed", s).failed());
        s.put("Battery.level", 10.0);
        assertEquals(List.of("C07_battery_level_min", "C15_armed_battery"), evaluator().evaluate("Armed", s).failed());
        assertEquals(List.of("C07_battery_level_min"), evaluator().evaluate("Disarmed", s).failed());
    }

    @Test
    void shouldCheckTheRangefinderOnlyBetweenOneAndThirtyMetresScaledWithTheHeight() {
        Map<String, Double> s = nominal();
        s.put("RangeFinder.distance", 50.0);
        for (double altitude : new double[] {0.999, 30.001}) {
            s.put("LocationGlobalRelative.altitude_AGL", altitude);
            assertFalse(evaluator().evaluate("Armed", s).failed().contains("F02_rangefinder_altitude"), "" + altitude);
        }
        s.put("LocationGlobalRelative.altitude_AGL", 30.0);
        assertTrue(evaluator().evaluate("Armed", s).failed().contains("F02_rangefinder_altitude"));
        s.put("RangeFinder.distance", 30.0 * 1.22 + 1);
        assertFalse(evaluator().evaluate("Armed", s).failed().contains("F02_rangefinder_altitude"));
        s.put("RangeFinder.distance", 27.5);
        assertFalse(evaluator().evaluate("Armed", s).failed().contains("F02_rangefinder_altitude"));
        s.put("RangeFinder.distance", 27.499);
        assertTrue(evaluator().evaluate("Armed", s).failed().contains("F02_rangefinder_altitude"));
    }

    /** C16 and C18 judge a take-off climbing at the take-off's rate (vz >= -3 m/s), not a throttle climb. */
    @ParameterizedTest(name = "{0} applies only while vz >= -3")
    @MethodSource("takeOffClimbRows")
    void shouldJudgeTheTakeOffOnlyAtTheTakeOffsClimbRate(Row row) {
        Map<String, Double> s = nominal();
        s.put(row.key(), row.hi() + 1);
        s.put("Velocity.vz", -3.0);
        assertTrue(evaluator().evaluate("TakeOff", s).failed().contains(row.id()));
        s.put("Velocity.vz", -3.001);
        ConstraintEvaluator.Result fast = evaluator().evaluate("TakeOff", s);
        assertFalse(fast.failed().contains(row.id()) || fast.undefined().contains(row.id()), fast::toString);
    }

    /**
     * C18 counts the height a climbing take-off still needs to stop at 1 m/s/s (climb^2 / 2), so that one arriving
     * too fast to stop below 12 m (TAKEOFF_OVERSHOOT) fails as it arrives; a descending sample adds nothing.
     */
    @ParameterizedTest(name = "vz {0} at {1} m -> violated={2}")
    @CsvSource({
        "-2.0, 10.0, false", "-2.0, 10.001, true", "-2.5, 8.875, false", "-2.5, 8.876, true",
        "-1.0, 11.5, false", "-1.0, 11.501, true", "1.0, 12.0, false", "1.0, 12.001, true", "-3.001, 20.0, false"})
    void shouldCountTheStoppingHeightOfAClimbingTakeOff(double vz, double altitude, boolean violated) {
        Map<String, Double> s = nominal();
        s.put("Velocity.vz", vz);
        s.put("LocationGlobalRelative.altitude_AGL", altitude);
        ConstraintEvaluator.MarginResult r = evaluator().evaluateMargins("TakeOff", s);
        assertEquals(violated, r.verdicts().failed().contains("C18_takeoff_altitude"), r::toString);
        assertEquals(violated, r.margins().get("C18_takeoff_altitude") < 0, r::toString);
    }

    static Stream<Row> takeOffClimbRows() {
        return TABLE.stream().filter(r -> r.id().startsWith("C16_") || r.id().startsWith("C18_"));
    }

    @Test
    void shouldAskForTheBatteryVoltageOnlyWithThirtyPercentOrMoreLeft() {
        Map<String, Double> s = nominal();
        s.put("Battery.voltage", 9.0);
        s.put("Battery.level", 29.999);
        assertFalse(evaluator().evaluate("Armed", s).failed().contains("F03_battery_voltage"));
        s.put("Battery.level", 30.0);
        assertTrue(evaluator().evaluate("Armed", s).failed().contains("F03_battery_voltage"));
    }
}
