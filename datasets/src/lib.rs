//! Flights catbench can trust before a lab's own arrive: the closed-loop
//! simulator of the catenary robot and the paper's experiments as scenarios.
