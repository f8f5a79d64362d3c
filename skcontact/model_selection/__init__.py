"""The paper's evaluation protocol: resampled learning curves with nested grid searches.

Kroemer et al. (2018), Sections 3.1.2, 3.2.1 and 3.3.1, evaluate every representation with
an outer K-fold cross-validation; for each outer fold and each training-set size they draw
25 training sets *with replacement* from the fold's training pool, select the kernel's
hyperparameters by an inner five-fold grid search on each drawn set, and score the refitted
classifier on the fold's test samples. :func:`contact_learning_curve` implements this
protocol for any scikit-learn classifier or pipeline. :class:`ContactGridSearchCV` is a
``GridSearchCV`` that computes each kernel setting's Gram matrix once and fits the
classifiers on threads.
"""

from ._grid import ContactGridSearchCV
from ._learning_curve import contact_learning_curve
from ._result import LearningCurveResult

__all__ = ["ContactGridSearchCV", "LearningCurveResult", "contact_learning_curve"]
