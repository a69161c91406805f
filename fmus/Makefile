# The paper's seven FMUs (the arm, the RC controller and the closed loop), each
# exported and checked by `blockrc export`.
# make            -> all seven;  make clean -> remove them.
BLOCKRC ?= blockrc

# An FMU is rebuilt when its recipe, the shared C or the exporter changes.
EXPORTER = $(wildcard ../blockrc/fmi/export/c/*.[ch]) $(wildcard ../blockrc/fmi/export/*.py)

FMUS = arm_me_fmi2.fmu arm_cs_fmi2.fmu arm_me_fmi3.fmu arm_cs_fmi3.fmu \
       rc_controller_cs_fmi2.fmu rc_controller_cs_fmi3.fmu closed_loop_cs_fmi3.fmu

all: $(FMUS)

arm_%_fmi2.fmu: arm.py $(EXPORTER)
	$(BLOCKRC) export $< --fmi-version 2 --fmi-type $* -o $@
arm_%_fmi3.fmu: arm.py $(EXPORTER)
	$(BLOCKRC) export $< --fmi-version 3 --fmi-type $* -o $@
rc_controller_cs_fmi2.fmu: rc_controller.py ../blockrc/paper/controller.py $(EXPORTER)
	$(BLOCKRC) export $< --fmi-version 2 --fmi-type cs -o $@
rc_controller_cs_fmi3.fmu: rc_controller.py ../blockrc/paper/controller.py $(EXPORTER)
	$(BLOCKRC) export $< --fmi-version 3 --fmi-type cs -o $@
closed_loop_cs_fmi3.fmu: closed_loop.py $(EXPORTER)
	$(BLOCKRC) export $< --fmi-version 3 --fmi-type cs -o $@

clean:
	rm -f $(FMUS)

.PHONY: all clean
