"""The application on top: the command line (:mod:`.cli`), one run written to a folder
(:mod:`.runner`), the paper's reproduction (:mod:`.reproduce`, :mod:`.readings`, :mod:`.report`,
:mod:`.figures`), plots (:mod:`.plotting`), the Meshcat recording (:mod:`.animation`) and atomic
file writing (:mod:`.outputs`)."""
