//! Electronic control block BEC (iterative learning + PI): Figs. 3-4, Table 1.
//!
//! Not built yet: see the controller issue.
