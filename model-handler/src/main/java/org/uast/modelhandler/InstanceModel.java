package org.uast.modelhandler;

import java.io.IOException;
import java.nio.file.Path;
import java.util.ArrayList;
import java.util.HashMap;
import java.util.LinkedHashMap;
import java.util.List;
import java.util.Map;

import org.eclipse.emf.common.util.URI;
import org.eclipse.emf.ecore.resource.Resource;
import org.eclipse.uml2.uml.Association;
import org.eclipse.uml2.uml.InstanceSpecification;
import org.eclipse.uml2.uml.InstanceValue;
import org.eclipse.uml2.uml.LiteralInteger;
import org.eclipse.uml2.uml.LiteralReal;
import org.eclipse.uml2.uml.Package;
import org.eclipse.uml2.uml.Property;
import org.eclipse.uml2.uml.Slot;
import org.eclipse.uml2.uml.UMLFactory;
import org.eclipse.uml2.uml.ValueSpecification;

/**
 * Instance Generator and Populator: one InstanceSpecification per domain class, a slot per property (owned and
 * stereotype-provided), a link per association; then, per sample, the observed slots are filled in place.
 *
 * <p>Mapping is by stereotype (Contract 1): the key {@code S.a} fills slot {@code a} of every class whose applied
 * stereotype is or specialises {@code S}, so a new domain model needs no code. A key absent from the sample empties
 * its slots (the constraint then evaluates to undefined). An integer value in an Integer slot is a LiteralInteger;
 * every other value is a LiteralReal, so a measurement keeps its precision whatever type the model declared.
 */
public final class InstanceModel {
    /** The largest sample accepted: more keys than any vehicle sends is a malformed request. */
    public static final int MAX_SAMPLE_KEYS = 4096;

    private final DomainModel model;
    private final Package instances;
    private final Map<DomainModel.DomainClass, InstanceSpecification> byClass = new LinkedHashMap<>();
    private final Map<String, List<Cell>> cellsByKey = new LinkedHashMap<>();

    /** One observed slot with its two reusable value holders. */
    private record Cell(Slot slot, LiteralReal real, LiteralInteger integer, boolean integerTyped) {
    }

    public InstanceModel(DomainModel model) {
        this.model = model;
        Resource resource = model.modelSet().resourceSet().createResource(URI.createURI("uast-instances:/"
                + model.root().getName() + ".instances.uml"));
        instances = UMLFactory.eINSTANCE.createPackage();
        instances.setName(model.root().getName() + "-instances");
        resource.getContents().add(instances);
        for (DomainModel.DomainClass c : model.classes()) {
            InstanceSpecification is = (InstanceSpecification) instances.createPackagedElement(instanceName(c),
                    org.eclipse.uml2.uml.UMLPackage.Literals.INSTANCE_SPECIFICATION);
            is.getClassifiers().add(c.type());
            byClass.put(c, is);
        }
        for (DomainModel.DomainClass c : model.classes()) {
            InstanceSpecification is = byClass.get(c);
            for (Property p : c.allProperties()) {
                Slot slot = is.createSlot();
                slot.setDefiningFeature(p);
            }
        }
        linkAssociations();
        for (DomainModel.Observation o : model.observations()) {
            Slot slot = slotOf(byClass.get(o.owner()), o.property());
            LiteralReal real = UMLFactory.eINSTANCE.createLiteralReal();
            LiteralInteger integer = UMLFactory.eINSTANCE.createLiteralInteger();
            // Contained once, the normal way; populate() then swaps them in and out without touching their
            // container (see there), and they notify no one: UML2's cache adapter would rescan the resource set.
            slot.getValues().add(real);
            slot.getValues().add(integer);
            values(slot).basicRemove(real, null);
            values(slot).basicRemove(integer, null);
            real.eSetDeliver(false);
            integer.eSetDeliver(false);
            cellsByKey.computeIfAbsent(o.key(), k -> new ArrayList<>())
                    .add(new Cell(slot, real, integer, "Integer".equals(o.type())));
        }
    }

    @SuppressWarnings("unchecked")
    private static org.eclipse.emf.ecore.util.InternalEList<ValueSpecification> values(Slot slot) {
        return (org.eclipse.emf.ecore.util.InternalEList<ValueSpecification>) slot.getValues();
    }

    private static String instanceName(DomainModel.DomainClass c) {
        String n = c.name();
        return Character.toLowerCase(n.charAt(0)) + n.substring(1);
    }

    /** Composite and shared ends get an InstanceValue in the owner's slot, and each association a link instance. */
    private void linkAssociations() {
        Map<Association, InstanceSpecification> links = new HashMap<>();
        for (DomainModel.DomainClass c : model.classes()) {
            InstanceSpecification owner = byClass.get(c);
            for (Property end : c.associationEnds()) {
                DomainModel.DomainClass target = model.classes().stream().filter(d -> d.type() == end.getType())
                        .findFirst().orElse(null);
                if (target == null) {
                    continue;
                }
                InstanceValue value = UMLFactory.eINSTANCE.createInstanceValue();
                value.setInstance(byClass.get(target));
                slotOf(owner, end).getValues().add(value);
                Association a = end.getAssociation();
                InstanceSpecification link = links.computeIfAbsent(a, k -> {
                    InstanceSpecification l = (InstanceSpecification) instances.createPackagedElement(
                            (a.getName() == null ? "link" : a.getName()) + "-link",
                            org.eclipse.uml2.uml.UMLPackage.Literals.INSTANCE_SPECIFICATION);
                    l.getClassifiers().add(a);
                    return l;
                });
                for (Property member : a.getMemberEnds()) {
                    InstanceSpecification end2 = member == end ? byClass.get(target) : owner;
                    Slot s = link.createSlot();
                    s.setDefiningFeature(member);
                    InstanceValue v = UMLFactory.eINSTANCE.createInstanceValue();
                    v.setInstance(end2);
                    s.getValues().add(v);
                }
            }
        }
    }

    private static Slot slotOf(InstanceSpecification is, Property p) {
        for (Slot s : is.getSlots()) {
            if (s.getDefiningFeature() == p) {
                return s;
            }
        }
        throw new IllegalStateException("no slot for " + p.getQualifiedName());
    }

    public InstanceSpecification instanceOf(DomainModel.DomainClass c) {
        return byClass.get(c);
    }

    /** The flight-data keys this model fills. */
    public java.util.Set<String> keys() {
        return cellsByKey.keySet();
    }

    /**
     * Fills every observed slot from {@code sample}; keys the model does not use are ignored. The value holders
     * are swapped with the lists' basic operations: a normal add re-parents the holder, which makes UML2 rescan
     * every stereotype application of the resource set (milliseconds per sample). The holders keep the slot as
     * their container throughout, so the model stays well-formed for OCL and for saving.
     */
    public void populate(Map<String, Double> sample) {
        for (var e : cellsByKey.entrySet()) {
            Double v = sample.get(e.getKey());
            for (Cell cell : e.getValue()) {
                var values = values(cell.slot());
                ValueSpecification holder;
                if (v == null) {
                    holder = null;
                } else if (cell.integerTyped() && v == Math.rint(v) && Math.abs(v) < Integer.MAX_VALUE) {
                    cell.integer().setValue((int) v.doubleValue());
                    holder = cell.integer();
                } else {
                    cell.real().setValue(v);
                    holder = cell.real();
                }
                if (values.size() == 1 && values.basicGet(0) == holder) {
                    continue;
                }
                while (!values.isEmpty()) {
                    values.basicRemove(values.basicGet(0), null);
                }
                if (holder != null) {
                    values.basicAdd(holder, null);
                }
            }
        }
    }

    /** Checks a sample: numbers only, finite, not oversized; problems name the key. */
    public static void validate(Map<String, Double> sample, String where) {
        if (sample.size() > MAX_SAMPLE_KEYS) {
            throw new ModelException(Diagnostic.error(where, 0, 0, "oversized sample: " + sample.size()
                    + " keys, at most " + MAX_SAMPLE_KEYS, "sample"));
        }
        List<Diagnostic> problems = new ArrayList<>();
        for (var e : sample.entrySet()) {
            if (e.getValue() == null || e.getValue().isNaN() || e.getValue().isInfinite()) {
                problems.add(Diagnostic.error(where, 0, 0, "sample value is not a finite number: " + e.getValue(), e.getKey()));
            }
        }
        if (!problems.isEmpty()) {
            throw new ModelException(problems);
        }
    }

    /** Saves the instance model (with its current slot values) as UML. */
    public void save(Path path) {
        if (java.nio.file.Files.isDirectory(path)) {
            throw new ModelException(Diagnostic.error(path.toString(), 0, 0, "cannot save the instance model: it is a directory",
                    "saveInstanceModel"));
        }
        Resource target = model.modelSet().resourceSet().createResource(URI.createFileURI(path.toAbsolutePath().toString()));
        Package copy = org.eclipse.emf.ecore.util.EcoreUtil.copy(instances);
        target.getContents().add(copy);
        try {
            target.save(Map.of(org.eclipse.emf.ecore.xmi.XMLResource.OPTION_ENCODING, "UTF-8"));
        } catch (IOException e) {
            throw new ModelException(Diagnostic.error(path.toString(), 0, 0, "cannot save the instance model: " + KeyMapping.ioReason(path, e), "saveInstanceModel"));
        } finally {
            target.unload();
            model.modelSet().resourceSet().getResources().remove(target);
        }
    }
}
