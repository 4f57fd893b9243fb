# Robot models (MJCF). nao.xml is written by make_nao_xml.py and checked in.
# QMB_NAO_XML: absolute path of the NAO model, for the generator, simulator and tests.
set(QMB_NAO_XML ${CMAKE_CURRENT_SOURCE_DIR}/nao.xml CACHE INTERNAL "NAO MJCF model")
