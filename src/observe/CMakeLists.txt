# What is measured of the state: macroscopic quantities, micromechanics,
# the field's variables, the dynamic response per period, the energy balance.
vt_module(observe
  DEPENDS engine
  SOURCES
    dynamic_response.cpp
    energy_balance.cpp
    field_variables.cpp
    macroscopic.cpp
    micromechanics.cpp
    ring_down.cpp
)
