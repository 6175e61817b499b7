"""Verification of the production code against closed forms, kept out of the production
package: closed-form solutions (:mod:`verification.closed_forms`) and the elastic body's
verification report (``python -m verification.fem_report --out results/fem``)."""
